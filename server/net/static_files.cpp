#include "net/static_files.hpp"

#include <algorithm>
#include <array>
#include <system_error>
#include <utility>

#include "net/http_target.hpp"

namespace stance::net {

namespace {

StaticFile refuse(int status, std::string reason) {
  StaticFile result;
  result.status = status;
  result.reason = std::move(reason);
  return result;
}

/// True when `inner` is `outer` or lies below it (both canonical).
bool is_within(const std::filesystem::path& outer, const std::filesystem::path& inner) {
  auto o = outer.begin();
  auto i = inner.begin();
  for (; o != outer.end(); ++o, ++i) {
    if (o->empty()) continue;  // a trailing separator of outer
    if (i == inner.end() || *o != *i) return false;
  }
  return true;
}

}  // namespace

std::string content_type_for(const std::filesystem::path& file) {
  static constexpr std::array<std::pair<std::string_view, std::string_view>, 20> kTypes = {{
      {".html", "text/html; charset=utf-8"},
      {".htm", "text/html; charset=utf-8"},
      {".js", "text/javascript; charset=utf-8"},
      {".mjs", "text/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},
      {".json", "application/json"},
      {".map", "application/json"},
      {".txt", "text/plain; charset=utf-8"},
      {".md", "text/markdown; charset=utf-8"},
      {".svg", "image/svg+xml"},
      {".png", "image/png"},
      {".jpg", "image/jpeg"},
      {".jpeg", "image/jpeg"},
      {".gif", "image/gif"},
      {".ico", "image/vnd.microsoft.icon"},
      {".wasm", "application/wasm"},
      {".glb", "model/gltf-binary"},
      {".gltf", "model/gltf+json"},
      {".woff2", "font/woff2"},
      {".webp", "image/webp"},
  }};
  std::string extension = file.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(), [](unsigned char c) {
    return static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  });
  for (const auto& [ext, type] : kTypes) {
    if (ext == extension) return std::string(type);
  }
  return "application/octet-stream";
}

StaticFile resolve_static(const std::filesystem::path& root, std::string_view path) {
  if (root.empty()) return refuse(404, "not found");

  // Decode, then refuse anything that could name a file outside root, whatever its spelling.
  const std::optional<std::string> decoded = percent_decode(path, false);
  if (!decoded) return refuse(400, "malformed path");
  if (decoded->empty() || decoded->front() != '/') return refuse(400, "path must start with /");
  if (decoded->find('\\') != std::string::npos) return refuse(400, "backslash in path");
  std::string_view rest(*decoded);
  std::filesystem::path relative;
  while (!rest.empty()) {
    const std::size_t slash = rest.find('/');
    const std::string_view segment = rest.substr(0, slash);
    rest = slash == std::string_view::npos ? std::string_view{} : rest.substr(slash + 1);
    if (segment == "..") return refuse(400, "path traversal refused");
    if (segment.empty() || segment == ".") continue;
    relative /= std::string(segment);
  }

  // Resolve, following symbolic links, and check the result is still inside root.
  std::error_code ec;
  const std::filesystem::path canonical_root = std::filesystem::canonical(root, ec);
  if (ec) return refuse(404, "not found");
  std::filesystem::path file = std::filesystem::canonical(canonical_root / relative, ec);
  if (ec) return refuse(404, "not found");
  if (std::filesystem::is_directory(file, ec)) {
    file = std::filesystem::canonical(file / "index.html", ec);
    if (ec) return refuse(404, "not found");
  }
  if (!is_within(canonical_root, file)) return refuse(400, "path traversal refused");
  if (!std::filesystem::is_regular_file(file, ec)) return refuse(404, "not found");

  StaticFile result;
  result.status = 200;
  result.content_type = content_type_for(file);
  result.file = std::move(file);
  return result;
}

}  // namespace stance::net
