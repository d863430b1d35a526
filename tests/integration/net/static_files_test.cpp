#include "net/static_files.hpp"

#include <fstream>
#include <random>

#include <gtest/gtest.h>

namespace stance::net {
namespace {

namespace fs = std::filesystem;

void write_file(const fs::path& path, std::string_view content) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << content;
}

/// A temporary tree: <tmp>/www/{index.html, app.js, Style.CSS, sub/index.html, empty/},
/// <tmp>/secret.txt next to it and <tmp>/www/link -> <tmp> (a symbolic link out).
class StaticFilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    base_ = fs::temp_directory_path() /
            ("stance_static_test_" + std::to_string(std::random_device{}()));
    root_ = base_ / "www";
    write_file(root_ / "index.html", "<h1>index</h1>");
    write_file(root_ / "app.js", "export {}");
    write_file(root_ / "Style.CSS", "a{}");
    write_file(root_ / "sub" / "index.html", "sub");
    fs::create_directories(root_ / "empty");
    write_file(base_ / "secret.txt", "secret");
    fs::create_directory_symlink(base_, root_ / "link");
  }
  void TearDown() override { fs::remove_all(base_); }

  fs::path base_;
  fs::path root_;
};

TEST_F(StaticFilesTest, ServesFilesWithTheirTypes) {
  const StaticFile index = resolve_static(root_, "/");
  ASSERT_EQ(index.status, 200) << index.reason;
  EXPECT_EQ(index.file, fs::canonical(root_ / "index.html"));
  EXPECT_EQ(index.content_type, "text/html; charset=utf-8");
  EXPECT_EQ(resolve_static(root_, "/app.js").content_type, "text/javascript; charset=utf-8");
  EXPECT_EQ(resolve_static(root_, "/Style.CSS").content_type, "text/css; charset=utf-8");
  EXPECT_EQ(resolve_static(root_, "/sub/").file, fs::canonical(root_ / "sub" / "index.html"));
  EXPECT_EQ(resolve_static(root_, "/sub").file, fs::canonical(root_ / "sub" / "index.html"));
  EXPECT_EQ(resolve_static(root_, "//./app.js").status, 200);
  EXPECT_EQ(resolve_static(root_, "/%61pp.js").status, 200);  // %61 = 'a'
}

TEST_F(StaticFilesTest, MissingFilesAre404) {
  EXPECT_EQ(resolve_static(root_, "/nope.html").status, 404);
  EXPECT_EQ(resolve_static(root_, "/empty/").status, 404);  // a directory without index.html
  EXPECT_EQ(resolve_static(fs::path(), "/").status, 404);   // no static directory
  EXPECT_EQ(resolve_static(root_ / "missing", "/").status, 404);
}

TEST_F(StaticFilesTest, TraversalIsRefused) {
  for (const char* path :
       {"/../secret.txt", "/%2e%2e/secret.txt", "/%2E%2E/secret.txt", "/sub/../../secret.txt",
        "/sub/..%2f..%2fsecret.txt", "/..", "/a\\..\\secret.txt", "/%5c..%5csecret.txt"}) {
    const StaticFile result = resolve_static(root_, path);
    EXPECT_EQ(result.status, 400) << path;
    EXPECT_TRUE(result.file.empty()) << path;
  }
  // A symbolic link out of the directory is refused after resolving it.
  EXPECT_EQ(resolve_static(root_, "/link/secret.txt").status, 400);
  EXPECT_EQ(resolve_static(root_, "/%zz").status, 400);
  EXPECT_EQ(resolve_static(root_, "/a%00.html").status, 400);
}

TEST(ContentTypeTest, KnownAndUnknownExtensions) {
  EXPECT_EQ(content_type_for("a/b.mjs"), "text/javascript; charset=utf-8");
  EXPECT_EQ(content_type_for("x.json"), "application/json");
  EXPECT_EQ(content_type_for("x.svg"), "image/svg+xml");
  EXPECT_EQ(content_type_for("x.PNG"), "image/png");
  EXPECT_EQ(content_type_for("x.wasm"), "application/wasm");
  EXPECT_EQ(content_type_for("x.glb"), "model/gltf-binary");
  EXPECT_EQ(content_type_for("x"), "application/octet-stream");
  EXPECT_EQ(content_type_for("x.exe"), "application/octet-stream");
}

}  // namespace
}  // namespace stance::net
