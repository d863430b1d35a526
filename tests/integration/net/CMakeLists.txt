# Transport tests: the pure parts first, then the real server on 127.0.0.1 with a fake Service.
stance_add_test(rpc_test rpc_test.cpp stance_net_api)
stance_add_test(metrics_test metrics_test.cpp stance_net_api)
stance_add_test(envelope_test envelope_test.cpp stance_net)
stance_add_test(send_queue_test send_queue_test.cpp stance_net)
stance_add_test(token_bucket_test token_bucket_test.cpp stance_net)
stance_add_test(handshake_test handshake_test.cpp stance_net)
stance_add_test(static_files_test static_files_test.cpp stance_net)
stance_add_test(server_test server_test.cpp stance_net spdlog::spdlog)
