# libFuzzer targets (STANCE_FUZZ=ON, Clang): scripts/fuzz.sh builds them, makes their seed corpora
# from protocol/examples and the figure files, and runs each for a bounded time.
#
# protocol_fuzz: WebSocket text messages -> the transport's envelope check -> SceneService.
# figure_fuzz:   figure file text -> parse_figure_text -> build_model -> forward kinematics.

# stance_add_fuzzer(<name> <source> <libs...>): a libFuzzer executable (its own main), ASan+UBSan.
function(stance_add_fuzzer name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endfunction()

# The envelope check is the transport's own source, compiled in (stance_net's Beast sessions are
# not needed to reach the Service).
stance_add_fuzzer(protocol_fuzz protocol_fuzz.cpp stance_scene)
target_sources(protocol_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/server/net/envelope.cpp)
stance_add_fuzzer(figure_fuzz figure_fuzz.cpp stance_figure stance_kinematics)
