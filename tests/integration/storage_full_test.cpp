// A daemon whose cache file system is full: uploads and bakes that cannot be stored fail as a
// retryable RESOURCE_EXHAUSTED (exit 6, engine error "storage_full") whose message names no
// server path, and nothing partial is left. The full file system is a real one: a 3 MiB tmpfs
// mounted by the test (it needs root, as CI runs; elsewhere the test is skipped).
#include <gtest/gtest.h>
#include <sys/mount.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>

#include "harness.h"

namespace probebake::it {
namespace {

using namespace std::chrono_literals;

class SmallFileSystem {
 public:
  explicit SmallFileSystem(const std::string& dir) : dir_(dir) {
    mounted_ = ::geteuid() == 0 && ::mount("tmpfs", dir.c_str(), "tmpfs", 0, "size=3m") == 0;
    if (!mounted_) error_ = std::strerror(errno);
  }
  ~SmallFileSystem() {
    if (mounted_) ::umount2(dir_.c_str(), MNT_DETACH);
  }
  bool mounted() const { return mounted_; }
  const std::string& error() const { return error_; }

 private:
  std::string dir_;
  bool mounted_ = false;
  std::string error_;
};

TEST(StorageFull, UploadsAndBakesThatCannotBeStoredAreRetryableAndNameNoServerPath) {
  TempDir cache, sock, work;
  SmallFileSystem fs(cache.path());
  if (!fs.mounted()) GTEST_SKIP() << "cannot mount a tmpfs here (needs root): " << fs.error();
  Daemon d({"unix:" + (sock / "d.sock")}, {"--cache", cache.path(), "--cache-max-bytes", "0"});
  auto stub = d.Stub();
  // A small probe fits (about 400 KB of incompressible pixels).
  WriteNoiseProbe(work / "small.exr", 256, 128, 1);
  const std::string small = ReadFile(work / "small.exr");
  ASSERT_TRUE(Upload(*stub, small).ok());
  // A 6 MB probe does not.
  WriteNoiseProbe(work / "big.exr", 1024, 512, 2);
  const grpc::Status upload = Upload(*stub, ReadFile(work / "big.exr"));
  EXPECT_EQ(upload.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << upload.error_message();
  EXPECT_NE(upload.error_message().find("storage is full"), std::string::npos)
      << upload.error_message();
  EXPECT_EQ(upload.error_message().find(cache.path()), std::string::npos)
      << upload.error_message();
  // A bake whose outputs (a 256-texel float mirror level of noise: 4.7 MB) cannot be stored.
  const char* spec =
      R"({"input": {"face_size": 256}, "specular": {"lobe": "ggx", "levels": [{"roughness": 0}]}})";
  const StreamOutcome bake = BakeStream(*stub, MakeRequest(small, spec), 60s);
  EXPECT_EQ(bake.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED)
      << bake.status.error_message();
  ASSERT_NE(bake.Last(), nullptr);
  ASSERT_TRUE(bake.Last()->has_failed());
  EXPECT_EQ(bake.Last()->failed().engine_error(), "storage_full");
  EXPECT_EQ(bake.status.error_message().find(cache.path()), std::string::npos)
      << bake.status.error_message();
  // Through the CLI: exit 6 (retry later or elsewhere), no server path, no output folder.
  WriteFile(work / "spec.json", spec);
  const ProcessResult cli =
      RunProcess({PROBEBAKE_BIN, "bake", work / "small.exr", "--spec", work / "spec.json", "--out",
                  work / "out", "--server", d.addresses()[0]});
  EXPECT_EQ(cli.exit_code, 6) << cli.err;
  EXPECT_EQ(cli.err.find(cache.path()), std::string::npos) << cli.err;
  EXPECT_FALSE(std::filesystem::exists(work / "out"));
  // No temporary file is left in the store.
  for (const auto& e : std::filesystem::recursive_directory_iterator(cache.path()))
    EXPECT_EQ(e.path().filename().string().rfind(".tmp-", 0), std::string::npos) << e.path();
  EXPECT_EQ(d.Stop(), 0);
}

}  // namespace
}  // namespace probebake::it
