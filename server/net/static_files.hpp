#pragma once
/// Mapping a request path to a file of the static (viewer) directory, safely: the decoded path
/// may not climb out of the directory (no "..", no backslash, no NUL, and after resolving
/// symbolic links the file must still lie inside it). Pure apart from reading the file system.

#include <filesystem>
#include <string>
#include <string_view>

namespace stance::net {

/// The outcome of a lookup: 200 with the file and its Content-Type, or 400/404 with a reason.
struct StaticFile {
  int status = 404;
  std::filesystem::path file;  ///< the file to send, when status is 200
  std::string content_type;    ///< e.g. "text/html; charset=utf-8"
  std::string reason;          ///< why not, when status is not 200
};

/// Looks `path` (the request-target's path, still percent-encoded) up under `root`: "/" and any
/// path naming a directory serve its index.html. 400 when the path is malformed or tries to
/// leave `root` ("/../x", "/%2e%2e/x", "/a\\b"); 404 when there is no such regular file or
/// `root` is empty.
StaticFile resolve_static(const std::filesystem::path& root, std::string_view path);

/// The Content-Type for a file name by its extension (html, js, mjs, css, json, svg, png, jpg,
/// gif, ico, wasm, txt, map, glb, gltf, woff2...); "application/octet-stream" otherwise.
std::string content_type_for(const std::filesystem::path& file);

}  // namespace stance::net
