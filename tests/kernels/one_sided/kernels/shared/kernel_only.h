// Fixture of the shared-header rule's test: included by a kernel only, which the rule
// rejects.
