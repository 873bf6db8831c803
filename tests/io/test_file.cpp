// chibi::io::read_file under misuse (FIFOs, devices, directories, size limit) and the registry of
// temporary files that a signal handler removes (chibi::io::remove_temporaries).
#include "support/fixtures.hpp"

#include <chibi/io/file.hpp>

#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>

namespace fs = std::filesystem;

namespace {

/// The message of the chibi::Error (io_error) that read_file throws, or "" when it does not throw.
std::string read_error(const fs::path& p, std::uint64_t max_bytes = chibi::io::kMaxReadBytes) {
  try {
    (void)chibi::io::read_file(p, "test", max_bytes);
  } catch (const chibi::Error& e) {
    CHECK(e.code() == chibi::ErrorCode::io_error);
    return e.what();
  }
  return {};
}

}  // namespace

TEST_CASE("read_file reads a regular file whole") {
  const auto dir = chibi_test::temp_dir("file_read");
  const std::string text(200000, 'x');
  chibi_test::write_file(dir / "a.txt", text);
  CHECK(chibi::io::read_file(dir / "a.txt") == text);
  chibi_test::write_file(dir / "empty.txt", "");
  CHECK(chibi::io::read_file(dir / "empty.txt").empty());
  const std::string missing = read_error(dir / "none.txt");
  CHECK(missing.find("cannot open") != std::string::npos);
  CHECK(missing.find("none.txt") != std::string::npos);
}

TEST_CASE("read_file refuses a FIFO at once, naming it") {
  const auto dir = chibi_test::temp_dir("file_fifo");
  const fs::path fifo = dir / "pipe.obj";
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  const auto t = std::chrono::steady_clock::now();
  const std::string msg = read_error(fifo);  // no writer: opening it for reading would block
  CHECK(std::chrono::steady_clock::now() - t < std::chrono::seconds(2));
  CAPTURE(msg);
  CHECK(msg.find(fifo.string()) != std::string::npos);
  CHECK(msg.find("FIFO") != std::string::npos);
}

TEST_CASE("read_file refuses a directory and devices") {
  const auto dir = chibi_test::temp_dir("file_dir");
  std::string msg = read_error(dir);
  CAPTURE(msg);
  CHECK(msg.find("it is a directory") != std::string::npos);
  CHECK(msg.find(dir.string()) != std::string::npos);
  if (fs::exists("/dev/zero")) {  // would otherwise be read forever
    msg = read_error("/dev/zero");
    CHECK(msg.find("/dev/zero") != std::string::npos);
    CHECK(msg.find("character device") != std::string::npos);
  }
}

TEST_CASE("read_file refuses a file larger than the limit, naming the limit") {
  const auto dir = chibi_test::temp_dir("file_limit");
  chibi_test::write_file(dir / "big.txt", std::string(2048, 'x'));
  CHECK(chibi::io::read_file(dir / "big.txt", "test", 2048).size() == 2048);
  const std::string msg = read_error(dir / "big.txt", 1024);
  CAPTURE(msg);
  CHECK(msg.find("big.txt") != std::string::npos);
  CHECK(msg.find("2048 bytes") != std::string::npos);
  CHECK(msg.find("limit of 1 KiB") != std::string::npos);
  CHECK(chibi::io::kMaxReadBytes == (std::uint64_t{2} << 30));
}

TEST_CASE("remove_temporaries unlinks the registered temporary files only") {
  const auto dir = chibi_test::temp_dir("file_registry");
  chibi_test::write_file(dir / ".a.chibi-tmp-1", "a");
  chibi_test::write_file(dir / ".b.chibi-tmp-2", "b");
  const int a = chibi::detail::register_temporary(dir / ".a.chibi-tmp-1");
  const int b = chibi::detail::register_temporary(dir / ".b.chibi-tmp-2");
  REQUIRE(a >= 0);
  REQUIRE(b >= 0);
  CHECK(a != b);
  chibi::detail::release_temporary(b);  // renamed: no longer in flight
  chibi::io::remove_temporaries();
  CHECK(!fs::exists(dir / ".a.chibi-tmp-1"));
  CHECK(fs::exists(dir / ".b.chibi-tmp-2"));
  chibi::detail::release_temporary(a);
  // a completed write leaves nothing registered
  chibi::io::write_file_atomic(dir / "out.txt", "hello");
  for (const auto& s : chibi::detail::temporary_slots) CHECK(s.state.load() == 0);
  chibi::io::remove_temporaries();
  CHECK(chibi::io::read_file(dir / "out.txt") == "hello");
}
