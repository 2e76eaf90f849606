add_subdirectory(launch)
add_subdirectory(cli)
add_subdirectory(bench)
