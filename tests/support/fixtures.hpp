#pragma once
// Shared test helpers: where the real test characters are, and a skip for when they are absent.
#include <chibi/error.hpp>
#include <doctest/doctest.h>

#include <fstream>
#include <functional>

#include <filesystem>
#include <string>

namespace chibi_test {

/// Folder of the real test characters (../shared/data/meshes beside the project).
inline std::filesystem::path meshes_dir() { return std::filesystem::path(CHIBI_TEST_MESHES); }

/// Path of a real mesh, or an empty path (with a message) when the folder is missing.
inline std::filesystem::path real_mesh(const std::string& name) {
  const auto p = meshes_dir() / name;
  if (!std::filesystem::exists(p)) {
    MESSAGE("skipped: " << p.string() << " not found (the ../shared/data/meshes folder is absent)");
    return {};
  }
  return p;
}

/// A fresh temporary directory for a test's output files.
inline std::filesystem::path temp_dir(const std::string& tag) {
  auto d = std::filesystem::temp_directory_path() / ("chibi_test_" + tag);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

/// What f throws as a chibi::Error, or "(no exception)".
inline std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const chibi::Error& e) {
    return e.what();
  }
  return "(no exception)";
}

/// Writes s to the file p, bytes as they are.
inline void write_file(const std::filesystem::path& p, const std::string& s) {
  std::ofstream(p, std::ios::binary) << s;
}

}  // namespace chibi_test

/// Use at the top of a test case: returns from it (doctest counts it as passing, with a message)
/// when the real mesh is absent.
#define CHIBI_REQUIRE_MESH(var, name)             \
  const auto var = ::chibi_test::real_mesh(name); \
  if (var.empty()) return
