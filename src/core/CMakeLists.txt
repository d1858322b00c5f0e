add_library(ilgm_core error.cpp rng.cpp config.cpp hash.cpp suggest.cpp cpu_time.cpp safe_file.cpp)
add_library(ilgm::core ALIAS ilgm_core)
target_include_directories(ilgm_core PUBLIC ${CMAKE_SOURCE_DIR}/include ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(ilgm_core PUBLIC nlohmann_json::nlohmann_json PRIVATE OpenSSL::Crypto ilgm_build_flags)
