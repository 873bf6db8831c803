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
/// - The temporary files in flight are registered (a fixed table, no allocation) so that a
///   signal handler can remove them: remove_temporaries().
/// - read_file reads regular files only and never blocks on a FIFO or a device.

#include "chibi/error.hpp"

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdio>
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

/// "2 GiB", "64 MiB", "1 KiB" or "1000 bytes".
inline std::string size_text(std::uint64_t n) {
  const char* units[] = {"GiB", "MiB", "KiB"};
  const int shifts[] = {30, 20, 10};
  for (int k = 0; k < 3; ++k)
    if (n >= (std::uint64_t{1} << shifts[k]) && n % (std::uint64_t{1} << shifts[k]) == 0)
      return std::to_string(n >> shifts[k]) + " " + units[k] + " (" + std::to_string(n) + " bytes)";
  return std::to_string(n) + (n == 1 ? " byte" : " bytes");
}

#ifdef CHIBI_POSIX_FILES
/// What a file that is not a regular one is ("a FIFO (named pipe)", ...), nullptr for a regular file.
inline const char* file_kind(mode_t mode) {
  if (S_ISREG(mode)) return nullptr;
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe), not a regular file";
  if (S_ISCHR(mode)) return "a character device, not a regular file";
  if (S_ISBLK(mode)) return "a block device, not a regular file";
  if (S_ISSOCK(mode)) return "a socket, not a regular file";
  return "not a regular file";
}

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

/// The largest file read_file reads by default: 2 GiB.
inline constexpr std::uint64_t kMaxReadBytes = std::uint64_t{2} << 30;

/// @brief Reads a whole regular file into memory.
///
/// Only regular files are read: a directory, a FIFO, a character or block device (e.g. /dev/zero)
/// or a socket is refused with a message naming the path and what it is, without blocking (the
/// path is checked with stat, then opened with O_NONBLOCK and checked again with fstat, so a file
/// swapped in between is caught too). A file larger than `max_bytes` is refused naming the limit.
/// @param[in] where the function named in error messages
/// @param[in] max_bytes the largest size accepted (default kMaxReadBytes, 2 GiB)
/// @throws chibi::Error (io_error) naming the path when it cannot be opened or read, is not a
///         regular file or is larger than `max_bytes`.
inline std::string read_file(const std::filesystem::path& path, const char* where = "read_file",
                             std::uint64_t max_bytes = kMaxReadBytes) {
  using chibi::detail::fail;
  const auto too_large = [&](std::uint64_t size) {
    fail(ErrorCode::io_error, where, "cannot read '", path.string(), "': it is ", size,
         " bytes, more than the limit of ", chibi::detail::size_text(max_bytes));
  };
#ifdef CHIBI_POSIX_FILES
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    const int err = errno;
    fail(ErrorCode::io_error, where, "cannot open '", path.string(), "' for reading", chibi::detail::errno_text(err));
  }
  const auto refuse_kind = [&](mode_t mode) {
    if (const char* kind = chibi::detail::file_kind(mode))
      fail(ErrorCode::io_error, where, "cannot read '", path.string(), "': it is ", kind);
  };
  refuse_kind(st.st_mode);
  if (static_cast<std::uint64_t>(st.st_size) > max_bytes) too_large(static_cast<std::uint64_t>(st.st_size));
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) {
    const int err = errno;
    fail(ErrorCode::io_error, where, "cannot open '", path.string(), "' for reading", chibi::detail::errno_text(err));
  }
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    fail(ErrorCode::io_error, where, "cannot read '", path.string(), "'", chibi::detail::errno_text(err));
  }
  refuse_kind(st.st_mode);  // replaced between stat and open
  if (static_cast<std::uint64_t>(st.st_size) > max_bytes) too_large(static_cast<std::uint64_t>(st.st_size));
  std::string bytes;
  bytes.reserve(static_cast<std::size_t>(st.st_size));
  char buf[1 << 16];
  for (;;) {
    const ssize_t r = ::read(fd, buf, sizeof buf);
    if (r < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      fail(ErrorCode::io_error, where, "cannot read '", path.string(), "' (read ", bytes.size(), " of ", st.st_size,
           " bytes)", chibi::detail::errno_text(err));
    }
    if (r == 0) break;
    bytes.append(buf, static_cast<std::size_t>(r));
    if (bytes.size() > max_bytes) too_large(bytes.size());  // it grew while being read
  }
  return bytes;
#else
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status fst = fs::status(path, ec);
  if (!ec && fs::is_directory(fst))
    fail(ErrorCode::io_error, where, "cannot read '", path.string(), "': it is a directory");
  if (!ec && fs::exists(fst) && !fs::is_regular_file(fst))
    fail(ErrorCode::io_error, where, "cannot read '", path.string(), "': it is not a regular file");
  errno = 0;
  std::ifstream is(path, std::ios::binary);
  if (!is) {
    const int err = errno;
    fail(ErrorCode::io_error, where, "cannot open '", path.string(), "' for reading", chibi::detail::errno_text(err));
  }
  std::string bytes;
  is.seekg(0, std::ios::end);
  const std::streamoff size = is.tellg();
  if (size < 0) fail(ErrorCode::io_error, where, "cannot read '", path.string(), "': it is not seekable");
  if (static_cast<std::uint64_t>(size) > max_bytes) too_large(static_cast<std::uint64_t>(size));
  is.seekg(0, std::ios::beg);
  bytes.resize(static_cast<std::size_t>(size));
  if (size > 0) is.read(bytes.data(), static_cast<std::streamsize>(size));
  if (is.bad() || is.gcount() != static_cast<std::streamsize>(size))
    fail(ErrorCode::io_error, where, "cannot read '", path.string(), "' (read ", is.gcount(), " of ", size, " bytes)");
  return bytes;
#endif
}

/// @brief The temporary files of write_file_atomic in flight, for a signal handler to remove.
///
/// A fixed table of kMaxTemporaries absolute paths: a write registers its temporary file's name
/// before creating the file and clears the entry after the rename or the unlink. A write that finds
/// the table full or a path longer than kTemporaryPathBytes - 1 still happens, unregistered.
inline constexpr std::size_t kMaxTemporaries = 32;
inline constexpr std::size_t kTemporaryPathBytes = 4096;

}  // namespace chibi::io

namespace chibi::detail {

struct TemporarySlot {
  std::atomic<int> state{0};  // 0 free, 1 being written, 2 holds a path
  char path[chibi::io::kTemporaryPathBytes];
};
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs lock-free atomics");

inline TemporarySlot temporary_slots[chibi::io::kMaxTemporaries];

/// Registers `path` (made absolute); @return its slot, or -1 when it could not be registered.
inline int register_temporary(const std::filesystem::path& path) noexcept {
  std::string abs;
  try {
    std::error_code ec;
    const std::filesystem::path a = std::filesystem::absolute(path, ec);
    abs = ec ? path.string() : a.string();
  } catch (...) {
    return -1;
  }
  if (abs.size() + 1 > chibi::io::kTemporaryPathBytes) return -1;
  for (std::size_t k = 0; k < chibi::io::kMaxTemporaries; ++k) {
    int expected = 0;
    TemporarySlot& s = temporary_slots[k];
    if (!s.state.compare_exchange_strong(expected, 1, std::memory_order_acquire)) continue;
    std::memcpy(s.path, abs.c_str(), abs.size() + 1);
    s.state.store(2, std::memory_order_release);
    return static_cast<int>(k);
  }
  return -1;
}

/// Clears a slot register_temporary gave (-1: nothing).
inline void release_temporary(int slot) noexcept {
  if (slot >= 0) temporary_slots[slot].state.store(0, std::memory_order_release);
}

}  // namespace chibi::detail

namespace chibi::io {

/// @brief Removes the temporary files of the writes in flight (only unlink() calls:
/// async-signal-safe, for a SIGINT / SIGTERM / SIGHUP handler that then re-raises the signal).
/// The writes themselves then fail; call it only when the process is about to end.
inline void remove_temporaries() noexcept {
#ifdef CHIBI_POSIX_FILES
  const int saved = errno;
  for (auto& s : chibi::detail::temporary_slots)
    if (s.state.load(std::memory_order_acquire) == 2) ::unlink(s.path);
  errno = saved;
#else
  for (auto& s : chibi::detail::temporary_slots)
    if (s.state.load(std::memory_order_acquire) == 2) std::remove(s.path);
#endif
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
  int fd = -1, open_err = 0, slot = -1;
  for (int attempt = 0; attempt < 32 && fd < 0; ++attempt) {
    tmp = chibi::detail::temporary_name(target, &bytes);
    chibi::detail::release_temporary(slot);
    slot = chibi::detail::register_temporary(tmp);  // before the file exists
    fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
    open_err = errno;
    if (fd < 0 && open_err != EEXIST) break;
  }
  if (fd < 0) chibi::detail::release_temporary(slot);
  if (fd < 0)
    fail(ErrorCode::io_error, where, "cannot write '", path.string(), "': cannot create a temporary file in '",
         target.parent_path().empty() ? std::string(".") : target.parent_path().string(), "'",
         chibi::detail::errno_text(open_err));
  int err = chibi::detail::write_all(fd, bytes);
  if (!err && ::fsync(fd) != 0 && errno != EINVAL) err = errno;
  if (exists) ::fchmod(fd, static_cast<mode_t>(st.permissions()) & 07777);
  if (::close(fd) != 0 && !err) err = errno;
  if (!err && ::rename(tmp.c_str(), target.c_str()) != 0) err = errno;
  if (err) ::unlink(tmp.c_str());
  chibi::detail::release_temporary(slot);
  if (err) {
    fail(ErrorCode::io_error, where, "cannot write '", path.string(),
         "': ", err == ENOSPC ? "disk full" : "write failed", chibi::detail::errno_text(err));
  }
#else
  const fs::path tmp = chibi::detail::temporary_name(target, &bytes);
  const int slot = chibi::detail::register_temporary(tmp);
  {
    std::ofstream os(tmp, std::ios::binary | std::ios::trunc);
    os.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    os.close();
    if (!os) {
      fs::remove(tmp, ec);
      chibi::detail::release_temporary(slot);
      fail(ErrorCode::io_error, where, "cannot write '", path.string(),
           "': writing the temporary file failed (disk full?)");
    }
  }
  fs::rename(tmp, target, ec);
  if (ec) {
    std::error_code ignore;
    fs::remove(tmp, ignore);
  }
  chibi::detail::release_temporary(slot);
  if (ec) {
    fail(ErrorCode::io_error, where, "cannot write '", path.string(), "': ", ec.message());
  }
#endif
}

}  // namespace chibi::io
