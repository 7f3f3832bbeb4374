find_package(nlohmann_json 3.10 REQUIRED)
quadsmc_add_test(cli_test SOURCES cli_test.cc LIBS nlohmann_json::nlohmann_json)
target_compile_definitions(cli_test PRIVATE QUADSMC_BIN="$<TARGET_FILE:quadsmc>")
add_dependencies(cli_test quadsmc)
