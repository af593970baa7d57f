// Fixture of the shared-header rule's test: included by C++ only, which the rule rejects.
