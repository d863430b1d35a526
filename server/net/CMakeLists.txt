# The network transport: HTTP + WebSocket (Beast), JSON-RPC envelopes, limits, metrics.
#
# stance_net_api is what a Service (server/scene) needs: service.hpp, rpc.hpp and metrics.hpp,
# without Beast. stance_net is the server itself; the program links it with its Service.
add_library(stance_net_api
  rpc.cpp
  metrics.cpp)
target_link_libraries(stance_net_api PUBLIC stance_common nlohmann_json::nlohmann_json
                      PRIVATE fmt::fmt)

add_library(stance_net
  envelope.cpp
  send_queue.cpp
  server_config.cpp
  http_target.cpp
  handshake.cpp
  static_files.cpp
  server_state.cpp
  websocket_session.cpp
  http_session.cpp
  listener.cpp
  server.cpp)
target_link_libraries(stance_net
  PUBLIC stance_net_api Boost::headers Threads::Threads
  PRIVATE spdlog::spdlog stance_io_build_flags)
target_compile_definitions(stance_net PRIVATE STANCE_VERSION="${PROJECT_VERSION}")
