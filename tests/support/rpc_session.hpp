#pragma once
/// A test's connection to a real stance-server: connects, reads server.hello, and offers
/// result()/error() calls that expect a result or an error (failing the test otherwise) while
/// keeping the notifications read meanwhile for notification(). Also temp_dir() for a test's
/// data directory.
///
///   stance::test::ServerProcess server(STANCE_SERVER_BINARY, dir.string());
///   stance::test::RpcSession c(server.url());
///   const Json state = c.result("scene.get", {{"scene", "default"}});

#include <unistd.h>

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <gtest/gtest.h>

#include "support/ws_client.hpp"

namespace stance::test {

/// An empty directory under the system's temporary directory, unique to this process and
/// `name` (removed first if it exists; the caller removes it when done).
inline std::filesystem::path temp_dir(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("stance-it-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  return dir;
}

struct RpcSession {
  WsClient client;
  Json hello;
  /// Notifications read while waiting for responses, oldest first.
  std::vector<Json> seen;

  explicit RpcSession(const std::string& url) {
    const auto hs = client.connect(url);
    EXPECT_TRUE(hs.accepted) << hs.status << " " << hs.body;
    hello = client.receive_until_method("server.hello").value_or(Json());
  }
  /// The next notification `method`, from those already read or from the socket.
  std::optional<Json> notification(std::string_view method) {
    for (auto it = seen.begin(); it != seen.end(); ++it) {
      if (it->value("method", "") == method) {
        Json m = std::move(*it);
        seen.erase(it);
        return m;
      }
    }
    return client.receive_until_method(method);
  }
  /// The result of `method`; a test failure (and null) when it answers an error or nothing.
  Json result(std::string_view method, const Json& params = Json::object()) {
    const auto r = client.call(method, params, Milliseconds(-1), &seen);
    EXPECT_TRUE(r && r->contains("result")) << method << ": " << (r ? r->dump() : "no answer");
    return r && r->contains("result") ? (*r)["result"] : Json();
  }
  /// The error code `method` answers; a test failure (and 0) when it answers a result.
  int error(std::string_view method, const Json& params = Json::object()) {
    const auto r = client.call(method, params, Milliseconds(-1), &seen);
    EXPECT_TRUE(r && r->contains("error")) << method << ": " << (r ? r->dump() : "no answer");
    return r && r->contains("error") ? (*r)["error"]["code"].get<int>() : 0;
  }
};

}  // namespace stance::test
