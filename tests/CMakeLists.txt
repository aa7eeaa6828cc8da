# End-to-end and browser tests (unit tests sit beside the code).
add_subdirectory(browser)
