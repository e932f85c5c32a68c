// core::without_paths: what leaves the server for a remote client names no server path, and
// ordinary text (units, fractions, reasons) is left as it was.
#include <gtest/gtest.h>

#include "core/remote_text.hpp"

namespace {

using rmgs::core::without_paths;

TEST(WithoutPaths, AbsolutePathsAreReplaced) {
  EXPECT_EQ(without_paths("no map 'map-3' in /var/lib/rmgs/rmgs.db"),
            "no map 'map-3' in <server path>");
  EXPECT_EQ(without_paths("SQLite: running 'x' on '/data/rmgs.db': disk I/O error"),
            "SQLite: running 'x' on '<server path>': disk I/O error");
  EXPECT_EQ(without_paths("/tmp/a/b.ply: cannot write: Not a directory"),
            "<server path>: cannot write: Not a directory");
  EXPECT_EQ(without_paths("cannot read /srv/x.tum."), "cannot read <server path>.");
  EXPECT_EQ(without_paths("file=/etc/rmgs/token,"), "file=<server path>,");
  EXPECT_EQ(without_paths("(/rmgs.db)"), "(<server path>)");
  EXPECT_EQ(without_paths("[\"/a/b\", \"/c/d\"]"), "[\"<server path>\", \"<server path>\"]");
}

TEST(WithoutPaths, OrdinaryTextStays) {
  for (const char* s :
       {"lidar: stamp went backwards", "accel 9.8 m/s^2", "3/4 of the scans", "a lone / slash",
        "imu: rate 1/200 s", "session 'ses-1' is finished", "/", "ratio 1/2."})
    EXPECT_EQ(without_paths(s), s);
}

TEST(WithoutPaths, ControlCharactersCannotForgeLines) {
  EXPECT_EQ(without_paths("bad\nERROR forged line\r\x1b[31m"), "bad ERROR forged line  [31m");
}

}  // namespace
