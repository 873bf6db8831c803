#pragma once
/// @file io/file.hpp
/// @brief chibi's one whole-file reader and its one atomic file writer, used by the mesh and
/// skeleton I/O, the PNG writer, chibify and chibi-bench.
///
/// Decisions:
/// - A write goes to a fresh temporary file in the target's folder (a unique name created with
///   O_CREAT | O_EXCL | O_NOFOLLOW, so an existing file or a planted symbolic link is never
///   opened), is flushed to disk (fsync) and renamed onto the target. The target is then either
///   untouched or complete, never partial; on any failure the temporary file is removed.
/// - A target that is a symbolic link is written through: the file it points to is replaced,
///   the link stays.
/// - A target that exists and is not a regular file (a device such as /dev/null, a FIFO) is
///   written in place, never replaced by a regular file. A directory is refused.
/// - A replaced file keeps its permission bits.

#include "chibi/error.hpp"

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <system_error>

#if defined(__unix__) || defined(__APPLE__)
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#define CHIBI_POSIX_FILES 1
#endif

namespace chibi::detail {

inline std::string errno_text(int err) { return err ? std::string(" (") + std::strerror(err) + ")" : std::string(); }

/// A name for a temporary file beside `target` that is unlikely to exist.
inline std::filesystem::path temporary_name(const std::filesystem::path& target, const void* salt) {
  static std::atomic<unsigned long long> counter{0};
  const unsigned long long tag =
      static_cast<unsigned long long>(std::chrono::steady_clock::now().time_since_epoch().count()) ^
      (counter.fetch_add(1) * 0x9E3779B97F4A7C15ull) ^ reinterpret_cast<std::uintptr_t>(salt);
  static const char* digits = "0123456789abcdef";
  std::string hex(12, '0');
  for (int k = 0; k < 12; ++k) hex[static_cast<std::size_t>(k)] = digits[(tag >> (4 * k)) & 0xF];
  return target.parent_path() / ("." + target.filename().string() + ".chibi-tmp-" + hex);
}

#ifdef CHIBI_POSIX_FILES
/// Writes all bytes to an open descriptor. @return 0 or the errno of the failure.
inline int write_all(int fd, std::string_view bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t w = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (w < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    if (w == 0) return EIO;
    done += static_cast<std::size_t>(w);
  }
  return 0;
}
#endif

}  // namespace chibi::detail

namespace chibi::io {

/// @brief Reads a whole file into memory.
/// @param[in] where the function named in error messages
/// @throws chibi::Error (io_error) naming the path when it cannot be opened or read, or is a
///         directory.
inline std::string read_file(const std::filesystem::path& path, const char* where = "read_file") {
  using chibi::detail::fail;
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    fail(ErrorCode::io_error, where, "cannot read '", path.string(), "': it is a directory");
  errno = 0;
  std::ifstream is(path, std::ios::binary);
  if (!is) {
    const int err = errno;
    fail(ErrorCode::io_error, where, "cannot open '", path.string(), "' for reading",
         err ? std::string(" (") + std::strerror(err) + ")" : std::string());
  }
  std::string bytes;
  is.seekg(0, std::ios::end);
  const std::streamoff size = is.tellg();
  if (size >= 0) {
    is.seekg(0, std::ios::beg);
    bytes.resize(static_cast<std::size_t>(size));
    if (size > 0) is.read(bytes.data(), static_cast<std::streamsize>(size));
    if (is.bad() || is.gcount() != static_cast<std::streamsize>(size))
      fail(ErrorCode::io_error, where, "cannot read '", path.string(), "' (read ", is.gcount(), " of ", size,
           " bytes)");
  } else {  // not seekable: read in chunks
    is.clear();
    char buf[1 << 16];
    while (is.read(buf, sizeof buf) || is.gcount() > 0) bytes.append(buf, static_cast<std::size_t>(is.gcount()));
    if (is.bad()) fail(ErrorCode::io_error, where, "cannot read '", path.string(), "'");
  }
  return bytes;
}

/// @brief Writes bytes to `path` atomically (see the file comment for the rules).
/// @param[in] where the function named in error messages
/// @throws chibi::Error (io_error) naming the path when the file cannot be written; the target is
///         then untouched and no temporary file is left.
inline void write_file_atomic(const std::filesystem::path& path, std::string_view bytes,
                              const char* where = "write_file") {
  namespace fs = std::filesystem;
  using chibi::detail::fail;
  const fs::path name = path.filename();
  if (name.empty() || name == "." || name == "..")
    fail(ErrorCode::io_error, where, "cannot write '", path.string(), "': not a file name");
  fs::path target = path;
  std::error_code ec;
  if (fs::is_symlink(path, ec)) {
    const fs::path real = fs::canonical(path, ec);
    if (!ec) target = real;
  }
  const fs::file_status st = fs::status(target, ec);
  const bool exists = !ec && fs::exists(st);
  if (exists && fs::is_directory(st))
    fail(ErrorCode::io_error, where, "cannot write '", path.string(), "': it is a directory");
#ifdef CHIBI_POSIX_FILES
  if (exists && !fs::is_regular_file(st)) {  // a device or a FIFO: written in place, never replaced
    const int fd = ::open(target.c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
      const int err = errno;
      fail(ErrorCode::io_error, where, "cannot write '", path.string(),
           "': it is not a regular file and cannot be opened", chibi::detail::errno_text(err),
           err == ENXIO ? "; a FIFO needs a reader" : "");
    }
    const int flags = ::fcntl(fd, F_GETFL);
    if (flags >= 0) ::fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
    const int err = chibi::detail::write_all(fd, bytes);
    ::close(fd);
    if (err)
      fail(ErrorCode::io_error, where, "cannot write '", path.string(), "': writing ", bytes.size(), " bytes failed",
           chibi::detail::errno_text(err), err == ENOSPC ? ": disk full" : "");
    return;
  }
  fs::path tmp;
  int fd = -1, open_err = 0;
  for (int attempt = 0; attempt < 32 && fd < 0; ++attempt) {
    tmp = chibi::detail::temporary_name(target, &bytes);
    fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
    open_err = errno;
    if (fd < 0 && open_err != EEXIST) break;
  }
  if (fd < 0)
    fail(ErrorCode::io_error, where, "cannot write '", path.string(), "': cannot create a temporary file in '",
         target.parent_path().empty() ? std::string(".") : target.parent_path().string(), "'",
         chibi::detail::errno_text(open_err));
  int err = chibi::detail::write_all(fd, bytes);
  if (!err && ::fsync(fd) != 0 && errno != EINVAL) err = errno;
  if (exists) ::fchmod(fd, static_cast<mode_t>(st.permissions()) & 07777);
  if (::close(fd) != 0 && !err) err = errno;
  if (!err && ::rename(tmp.c_str(), target.c_str()) != 0) err = errno;
  if (err) {
    ::unlink(tmp.c_str());
    fail(ErrorCode::io_error, where, "cannot write '", path.string(),
         "': ", err == ENOSPC ? "disk full" : "write failed", chibi::detail::errno_text(err));
  }
#else
  const fs::path tmp = chibi::detail::temporary_name(target, &bytes);
  {
    std::ofstream os(tmp, std::ios::binary | std::ios::trunc);
    os.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    os.close();
    if (!os) {
      fs::remove(tmp, ec);
      fail(ErrorCode::io_error, where, "cannot write '", path.string(),
           "': writing the temporary file failed (disk full?)");
    }
  }
  fs::rename(tmp, target, ec);
  if (ec) {
    std::error_code ignore;
    fs::remove(tmp, ignore);
    fail(ErrorCode::io_error, where, "cannot write '", path.string(), "': ", ec.message());
  }
#endif
}

}  // namespace chibi::io
