#include "core/error.h"

#include <cstdio>

int main() { std::puts("bendray " BENDRAY_VERSION); return bendray::kExitSuccess; }
