# Benchmarks: separate executables/commands, never ctest tests.
