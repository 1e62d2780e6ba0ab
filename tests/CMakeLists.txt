# End-to-end tests of the volmesh command: what a user types, what it prints, which exit status.
add_test(NAME cli.info COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_info.sh $<TARGET_FILE:volmesh> ${VOLMESH_TESTDATA_DIR})
