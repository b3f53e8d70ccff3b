# The daemon's fuzz harness (libFuzzer) and its seed corpus generator. Built only with clang and
# -DPENDULUM_FUZZ=ON (scripts/fuzz.sh configures such a build with ASan + UBSan everywhere).
add_executable(pendulum-lli-fuzz fuzz_daemon.cpp)
target_link_libraries(pendulum-lli-fuzz PRIVATE pendulum::lli_core spdlog::spdlog)
target_compile_options(pendulum-lli-fuzz PRIVATE -fsanitize=fuzzer)
target_link_options(pendulum-lli-fuzz PRIVATE -fsanitize=fuzzer)

add_executable(pendulum-lli-fuzz-corpus make_corpus.cpp)
target_link_libraries(pendulum-lli-fuzz-corpus PRIVATE pendulum::proto)
