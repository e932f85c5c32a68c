// The web app's files: which URL paths name a file, and that nothing outside the web root is
// ever read, however the path is spelled (absolute, "//", "..", hidden, backslashes, NUL,
// symlinks out of the root).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "viewer/web_files.hpp"

namespace {

using namespace rmgs::viewer;
namespace fs = std::filesystem;

TEST(WebRelativePath, PlainPathsMapInsideTheRoot) {
  EXPECT_EQ(web_relative_path("/"), "index.html");
  EXPECT_EQ(web_relative_path("/index.html"), "index.html");
  EXPECT_EQ(web_relative_path("/assets/app-1f3e.js"), "assets/app-1f3e.js");
  EXPECT_EQ(web_relative_path("/a+b c.txt"), "a+b c.txt");  // odd but harmless names
}

TEST(WebRelativePath, HostilePathsAreRefused) {
  for (const std::string& p : std::vector<std::string>{"",
                                                       "index.html",
                                                       "//etc/hostname",
                                                       "///etc/hostname",
                                                       "/assets//app.js",
                                                       "/assets/",
                                                       "/..",
                                                       "/../etc/passwd",
                                                       "/assets/../index.html",
                                                       "/assets/..",
                                                       "/./index.html",
                                                       "/.env",
                                                       "/assets/.git/config",
                                                       "/assets\\..\\index.html",
                                                       "/..\\etc",
                                                       std::string("/index.html\0.png", 16),
                                                       "/a\nb",
                                                       "/a\rb",
                                                       "/a\x7f",
                                                       "/a\tb"}) {
    EXPECT_FALSE(web_relative_path(p).has_value()) << "'" << p << "'";
  }
}

class WebFilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    base_ = fs::path(RMGS_BINARY_DIR) / "tests" / "web_files" /
            ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(base_);
    root_ = base_ / "root";
    fs::create_directories(root_ / "assets");
    std::ofstream(root_ / "index.html") << "<!doctype html>";
    std::ofstream(root_ / "assets" / "app.js") << "app";
    std::ofstream(root_ / ".hidden") << "hidden";
    secret_ = base_ / "secret.txt";  // beside the root: must never be served
    std::ofstream(secret_) << kSecret;
  }
  static constexpr const char* kSecret = "TOKEN-8c1f0d";
  fs::path base_, root_, secret_;
};

TEST_F(WebFilesTest, ServesFilesInsideTheRoot) {
  const auto r = read_web_file(root_.string(), "/assets/app.js");
  ASSERT_TRUE(r.file);
  EXPECT_EQ(r.file->body, "app");
  EXPECT_EQ(r.file->content_type, "text/javascript; charset=utf-8");
  ASSERT_TRUE(read_web_file(root_.string(), "/").file);
}

TEST_F(WebFilesTest, AbsoluteAndTraversingPathsReadNothingOutside) {
  // The defect of issue 18: "//<absolute path>" joined onto the root replaced it.
  for (const std::string& p :
       std::vector<std::string>{"/" + secret_.string(), "//" + secret_.string(), "/../secret.txt",
                                "/assets/../../secret.txt", "/.hidden", "/assets", "/nope.js"}) {
    const auto r = read_web_file(root_.string(), p);
    EXPECT_FALSE(r.file) << p;
    EXPECT_EQ(r.error, WebFileError::kNotFound) << p;
  }
}

TEST_F(WebFilesTest, SymlinksAreFollowedOnlyWhenTheyStayInside) {
  fs::create_symlink(secret_, root_ / "out.txt");
  fs::create_directory_symlink(base_, root_ / "up");
  fs::create_symlink(root_ / "assets" / "app.js", root_ / "in.js");
  EXPECT_FALSE(read_web_file(root_.string(), "/out.txt").file);
  EXPECT_FALSE(read_web_file(root_.string(), "/up/secret.txt").file);
  const auto in = read_web_file(root_.string(), "/in.js");
  ASSERT_TRUE(in.file);
  EXPECT_EQ(in.file->body, "app");
}

TEST_F(WebFilesTest, AWebRootThatIsASymlinkStillServesItsFiles) {
  fs::create_directory_symlink(root_, base_ / "root_link");
  ASSERT_TRUE(read_web_file((base_ / "root_link").string(), "/assets/app.js").file);
  fs::create_symlink(secret_, root_ / "out.txt");
  EXPECT_FALSE(read_web_file((base_ / "root_link").string(), "/out.txt").file);
}

TEST_F(WebFilesTest, ARootWithoutIndexIsNotBuiltAndItsPageNamesNoPath) {
  const auto r = read_web_file((base_ / "empty").string(), "/");
  EXPECT_EQ(r.error, WebFileError::kNotBuilt);
  EXPECT_EQ(read_web_file("", "/").error, WebFileError::kNotBuilt);
  EXPECT_EQ(not_built_page().find(base_.string()), std::string::npos);
  EXPECT_NE(not_built_page().find("npm run build"), std::string::npos);
}

}  // namespace
