from railmdo.adapters.conformance import conformance_test

test_fd_example_conforms = conformance_test("fd_example")
