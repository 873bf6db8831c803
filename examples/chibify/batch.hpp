#pragma once
/// @file examples/chibify/batch.hpp
/// @brief chibify --batch IN_DIR -o OUT_DIR [--jobs N] [--format EXT] [options]: every mesh file
/// of IN_DIR, each stylized by a chibify process of its own, N at a time (issue 13, point 4).
///
/// Decisions:
/// - **Isolation by process.** Each character is this executable (/proc/self/exe, else argv[0])
///   started with posix_spawn and that character's arguments: a chibi::Error, a crash, a signal,
///   std::bad_alloc or the kernel's OOM killer ends that character only, and its memory goes back.
/// - **Staging.** A child writes into a private folder, OUT_DIR/.chibify-batch-XXXXXX/<k>/ (its
///   files, the report always asked for to give the timings and warnings, its stderr). Only after
///   it exits with 0 are its files copied into OUT_DIR, each with chibi's atomic writer
///   (chibi::io::write_file_atomic); a failed character writes nothing there, even when it died
///   between two of its files. The staging folder is removed at the end and on SIGINT, SIGTERM or
///   SIGHUP (which are passed on to the running children). SIGPIPE is ignored: when stdout's
///   reader goes away the lines are lost but the characters are still done.
/// - **Checks before the run.** The options are checked once, as chibify checks them (a usage
///   error: one line on stderr, exit 2, nothing run or written); then each character's command
///   line with its real output paths; then across characters: an output that is another
///   character's input, or the output of two characters (a.obj and a.ply both give a.obj), refuses
///   those characters (failed, nothing run), never the batch.
/// - **Order and independence of N.** Characters start in sorted order of their file names (bytes)
///   and their lines are printed in that order, whatever N and whichever finishes first. A child
///   gets --threads max(1, cores / N) unless --threads was given; results do not depend on it.
/// - **Exit code**: 0 when every character succeeded (also when there is none), 1 when one or more
///   failed (their lines say why), 2 for a usage error before anything ran.
#include <chibi/error.hpp>
#include <chibi/geometry/parallel.hpp>
#include <chibi/io/file.hpp>
#include <chibi/io/gltf.hpp>
#include <chibi/io/io.hpp>
#include <chibi/timings.hpp>

#include "common/json.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <functional>
#include <iostream>
#include <map>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

extern char** environ;

namespace chibify {

/// @brief One flag of chibify's table, as the batch needs it to walk the command line.
struct BatchFlag {
  std::string name;        // "--preview"
  std::string short_name;  // "-o", or empty
  bool takes_value = false;
};

/// @brief What the batch takes from chibify itself: its flags, which files it reads, its checks.
struct BatchTool {
  std::vector<BatchFlag> flags;
  std::function<bool(const std::string& file_name)> reads;  // a file chibify reads as a character
  // Parses and checks one run's arguments (no argv[0]) as chibify does; throws its error.
  std::function<void(const std::vector<std::string>& args)> check;
};

/// @brief The batch's own flags.
struct BatchOptions {
  std::string in_dir, out_dir;  // --batch, -o
  std::string format;           // --format: the outputs' extension (default obj)
  int jobs = 0;                 // --jobs: characters at once; 0 for the core count
};

/// @brief chibify's one-line form of an error message: no newline, "chibify: ..." in front.
inline std::string error_line(std::string msg) {
  for (char& c : msg)
    if (c == '\n') c = ' ';
  if (msg.rfind("chibi::chibify", 0) == 0) msg.erase(0, 7);  // chibify's own errors, thrown with chibi::fail
  if (msg.rfind("chibify", 0) != 0) msg = "chibify: " + msg;
  return msg;
}

namespace batch_detail {

namespace fs = std::filesystem;
using clock_type = std::chrono::steady_clock;

constexpr int kMaxJobs = 256;

// The flags whose value names a file of each character: with --batch, a suffix of its stem.
constexpr const char* kPerCharacter[] = {"--preview", "--report", "--save-skeleton", "--save-deformed-skeleton",
                                         "--save-input"};
// The batch's own flags, not given to the characters (they always run --quiet).
constexpr const char* kOwn[] = {"--batch", "--output", "--jobs", "--format", "--quiet", "--verbose"};

template <std::size_t N>
bool one_of(const std::string& s, const char* const (&list)[N]) {
  return std::find(std::begin(list), std::end(list), s) != std::end(list);
}

// ---- signals: passed on to the children, then the staging folder is removed and the batch ends as
// the signal would
inline volatile std::sig_atomic_t stop_signal = 0;
inline volatile std::sig_atomic_t running_pids[kMaxJobs] = {};

inline void on_signal(int sig) {
  stop_signal = sig;
  for (int k = 0; k < kMaxJobs; ++k)
    if (running_pids[k] > 0) ::kill(static_cast<pid_t>(running_pids[k]), sig);
  chibi::io::remove_temporaries();  // async-signal-safe: unlink() only
}

inline void install_signal_handlers() {
  // a reader that goes away (chibify --batch ... | head -1) must not end the batch with its
  // children running and the staging folder left: the lines are lost, the characters are finished
  ::signal(SIGPIPE, SIG_IGN);
  for (const int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old {};
    if (::sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;  // e.g. under nohup
    struct sigaction sa {};
    sa.sa_handler = on_signal;  // no SA_RESTART: waitpid returns EINTR
    sigemptyset(&sa.sa_mask);
    for (const int other : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&sa.sa_mask, other);
    ::sigaction(sig, &sa, nullptr);
  }
}

// ---- the command line --------------------------------------------------------------------------

struct CommandLine {
  std::vector<std::string> pass;                              // given to every character as is
  std::vector<std::pair<std::string, std::string>> suffixes;  // a per-character output flag, its suffix
  bool threads = false;                                       // --threads was given
};

inline CommandLine split_command_line(int argc, char** argv, const std::vector<BatchFlag>& flags) {
  CommandLine cl;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto f = std::find_if(flags.begin(), flags.end(), [&a](const BatchFlag& f) {
      return a == f.name || (!f.short_name.empty() && a == f.short_name);
    });
    if (f == flags.end()) {  // not reached: chibify's parser refused it
      cl.pass.push_back(a);
      continue;
    }
    const std::string value = f->takes_value && i + 1 < argc ? argv[++i] : "";
    if (one_of(f->name, kOwn)) continue;
    if (one_of(f->name, kPerCharacter)) {
      if (value.empty() || value.find('/') != std::string::npos || value == "." || value == "..")
        chibi::fail(chibi::ErrorCode::invalid_argument, "chibify", "with --batch, ", f->name,
                    " takes a suffix of each character's name (OUT_DIR/<stem><suffix>, e.g. .png or _sd.skel), got '",
                    value, "' (see chibify --help)");
      cl.suffixes.emplace_back(f->name, value);
      continue;
    }
    cl.threads = cl.threads || f->name == "--threads";
    cl.pass.push_back(a);
    if (f->takes_value) cl.pass.push_back(value);
  }
  return cl;
}

// ---- the characters ----------------------------------------------------------------------------

struct Character {
  std::string input;               // IN_DIR/<name>
  std::string stem;                // <name> without its extension
  std::vector<std::string> names;  // its output files' names: <stem>.<ext>, then <stem><suffix> in flag order
  int report = -1;                 // the index in names of the user's --report, or -1
  std::string refused;             // why it does not run (set before the run)
  // the run
  fs::path staging;  // its private folder
  pid_t pid = 0;
  clock_type::time_point start;
  bool ran = false, done = false, ok = false;
  int exit_code = -1, signal = 0;
  double wall_ms = 0;
  std::string error, timings = "{}", warnings = "[]";
  std::vector<std::string> written;  // OUT_DIR/<name>, in order
};

// chibify's arguments for one character whose outputs go into `folder`.
inline std::vector<std::string> character_args(const CommandLine& cl, const Character& c, const fs::path& folder) {
  std::vector<std::string> args = cl.pass;
  args.push_back(c.input);
  args.push_back("-o");
  args.push_back((folder / c.names[0]).string());
  for (std::size_t k = 0; k < cl.suffixes.size(); ++k) {
    args.push_back(cl.suffixes[k].first);
    args.push_back((folder / c.names[k + 1]).string());
  }
  return args;
}

// The file names of IN_DIR that chibify reads, sorted (bytes); `ignored` counts the other entries.
inline std::vector<std::string> list_inputs(const std::string& in_dir, const BatchTool& tool, std::size_t& ignored) {
  std::error_code ec;
  if (!fs::is_directory(in_dir, ec))
    chibi::fail(chibi::ErrorCode::io_error, "chibify", "--batch: '", in_dir, "' is not a folder");
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(in_dir)) {
    const std::string name = e.path().filename().string();
    if (tool.reads(name))
      names.push_back(name);
    else
      ++ignored;
  }
  std::sort(names.begin(), names.end());
  return names;
}

// Refuses the characters whose output is another's input, or the output of another too.
inline void refuse_collisions(std::vector<Character>& chars, const std::string& out_dir) {
  std::map<std::pair<dev_t, ino_t>, std::size_t> inputs;  // the files read, by device and inode
  for (std::size_t k = 0; k < chars.size(); ++k) {
    struct stat st {};
    if (::stat(chars[k].input.c_str(), &st) == 0) inputs.emplace(std::make_pair(st.st_dev, st.st_ino), k);
  }
  std::map<std::string, std::vector<std::size_t>> by_name;  // an output name -> the characters writing it
  for (std::size_t k = 0; k < chars.size(); ++k)
    for (const auto& n : chars[k].names) by_name[n].push_back(k);
  for (std::size_t k = 0; k < chars.size(); ++k) {
    Character& c = chars[k];
    for (const auto& n : c.names) {
      if (!c.refused.empty()) break;
      const std::string out = (fs::path(out_dir) / n).string();
      struct stat st {};
      if (::stat(out.c_str(), &st) == 0)
        if (const auto it = inputs.find({st.st_dev, st.st_ino}); it != inputs.end())
          c.refused = "chibify --batch: '" + out + "' is the input '" + chars[it->second].input +
                      "'; an output must not overwrite it";
      for (const std::size_t j : by_name[n])
        if (j != k && c.refused.empty())
          c.refused = "chibify --batch: '" + out + "' would also be written for '" + chars[j].input +
                      "'; rename one of them or use another OUT_DIR";
    }
  }
}

// ---- running one ---------------------------------------------------------------------------------

// The executable to start: this one (/proc/self/exe is the running binary even if its file was
// replaced since), else argv[0] looked up as the shell would.
inline std::string own_executable(const char* argv0, bool& search_path) {
  search_path = false;
  if (::access("/proc/self/exe", X_OK) == 0) return "/proc/self/exe";
  const std::string a = argv0;
  search_path = a.find('/') == std::string::npos;
  return a;
}

// Starts chibify for one character: stdin and stdout /dev/null, stderr into its staging folder.
inline bool spawn(Character& c, const std::string& exe, bool search_path, const char* argv0,
                  const std::vector<std::string>& args, std::string& error) {
  const std::string err_path = (c.staging / "stderr.txt").string();
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<char*> av;
  av.push_back(const_cast<char*>(argv0));
  for (const auto& a : args) av.push_back(const_cast<char*>(a.c_str()));
  av.push_back(nullptr);
  c.start = clock_type::now();
  const int rc = search_path ? ::posix_spawnp(&c.pid, exe.c_str(), &fa, nullptr, av.data(), environ)
                             : ::posix_spawn(&c.pid, exe.c_str(), &fa, nullptr, av.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) error = "chibify --batch: cannot start '" + exe + "': " + std::strerror(rc);
  return rc == 0;
}

// The value of the top-level member `key` of the JSON object `doc` on one line (white space outside
// strings dropped, ", " and ": " as examples::JsonWriter writes them); empty when it is absent.
inline std::string json_member(std::string_view doc, std::string_view key) {
  std::string out;
  int depth = 0, at = -1;  // at: the depth of the member being copied
  for (std::size_t i = 0; i < doc.size(); ++i) {
    const char c = doc[i];
    if (c == '"') {
      std::size_t j = i + 1;
      while (j < doc.size() && doc[j] != '"') j += doc[j] == '\\' ? 2 : 1;
      const std::string_view s = doc.substr(i, j + 1 - i);
      i = j;
      if (at >= 0) {
        out += s;
      } else if (depth == 1 && s.size() >= 2 && s.substr(1, s.size() - 2) == key) {
        std::size_t k = i + 1;
        while (k < doc.size() && std::isspace(static_cast<unsigned char>(doc[k]))) ++k;
        if (k < doc.size() && doc[k] == ':') at = depth, i = k;
      }
      continue;
    }
    if (std::isspace(static_cast<unsigned char>(c))) continue;
    if ((c == '}' || c == ']' || c == ',') && depth == at) return out;
    if (c == '{' || c == '[') ++depth;
    if (c == '}' || c == ']') --depth;
    if (at >= 0) out.append(1, c).append(c == ',' || c == ':' ? " " : "");
  }
  return out;
}

// After the child's end: its result, and its files copied into OUT_DIR when it succeeded.
inline void finish(Character& c, int status, const std::string& out_dir) {
  c.wall_ms = chibi::elapsed_ms(c.start);
  c.done = true;
  if (WIFEXITED(status)) c.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) c.signal = WTERMSIG(status);
  std::string err;
  try {
    err = chibi::io::read_file(c.staging / "stderr.txt", "chibify --batch");
  } catch (const chibi::Error&) {}
  while (!err.empty() && std::isspace(static_cast<unsigned char>(err.back()))) err.pop_back();
  for (char& ch : err)
    if (ch == '\n') ch = ' ';
  if (c.signal)
    c.error = "chibify --batch: killed by signal " + std::to_string(c.signal) + " (" + ::strsignal(c.signal) + ")" +
              (err.empty() ? "" : ": " + err);
  else if (c.exit_code != 0)
    c.error = err.empty() ? "chibify --batch: exit code " + std::to_string(c.exit_code) : err;
  if (!c.error.empty()) return;
  const fs::path out = c.staging / "out";
  try {
    const std::string report = chibi::io::read_file(
        c.report >= 0 ? out / c.names[static_cast<std::size_t>(c.report)] : c.staging / "report.json",
        "chibify --batch");
    if (const auto t = json_member(report, "timings_ms"); !t.empty()) c.timings = t;
    if (const auto w = json_member(report, "warnings"); !w.empty()) c.warnings = w;
    for (const auto& n : c.names) {
      const std::string target = (fs::path(out_dir) / n).string();
      chibi::io::write_file_atomic(target, chibi::io::read_file(out / n, "chibify --batch"), "chibify --batch");
      c.written.push_back(target);
    }
    c.ok = true;
  } catch (const std::exception& e) {
    c.error = error_line(e.what());
    for (const auto& w : c.written) ::unlink(w.c_str());  // the character writes nothing or everything
    c.written.clear();
  }
}

// ---- the JSON lines --------------------------------------------------------------------------------

inline std::string line(const Character& c) {
  examples::JsonWriter js(0);  // one line
  js.begin_object().field("input", c.input).field("status", c.ok ? "ok" : "failed");
  js.key("exit_code");
  c.ran && !c.signal ? js.value(c.exit_code) : js.null();
  js.key("signal");
  c.signal ? js.value(c.signal) : js.null();
  js.key("error");
  c.ok ? js.null() : js.value(c.refused.empty() ? c.error : c.refused);
  js.key("output");
  c.ok ? js.value(c.written.front()) : js.null();
  js.key("files").begin_array();
  for (const auto& w : c.written) js.value(w);
  js.end_array();
  js.field("wall_ms", c.wall_ms).key("timings_ms").raw(c.timings).key("warnings").raw(c.warnings);
  return js.end_object().str();
}

inline std::string summary(const std::vector<Character>& chars, std::size_t ignored, int jobs, double wall_ms) {
  const auto ok = static_cast<std::size_t>(std::count_if(chars.begin(), chars.end(), [](auto& c) { return c.ok; }));
  examples::JsonWriter js(0);
  js.begin_object().key("summary").begin_object();
  js.field("characters", chars.size()).field("ok", ok).field("failed", chars.size() - ok);
  js.field("ignored", ignored).field("jobs", jobs).field("wall_ms", wall_ms);
  return js.end_object().end_object().str();
}

// Removes a folder and what is in it when the batch ends, however it ends.
struct FolderGuard {
  fs::path path;
  ~FolderGuard() {
    std::error_code ec;
    if (!path.empty()) fs::remove_all(path, ec);
  }
};

}  // namespace batch_detail

/// @brief Runs chibify on every file of bo.in_dir that it reads (see the file's comment).
/// @param argv chibify's whole command line: every flag but the batch's own is given to each character
/// @return 0 when every character succeeded, 1 otherwise
/// @throws chibi::Error for a usage error, before anything is run or written
inline int run_batch(const BatchOptions& bo, int argc, char** argv, const BatchTool& tool) {
  namespace bd = batch_detail;
  namespace fs = std::filesystem;
  const auto t_start = bd::clock_type::now();
  // === The options, checked once
  if (bo.out_dir.empty()) chibi::fail(chibi::ErrorCode::invalid_argument, "chibify", "--batch needs -o OUT_DIR");
  const std::string ext = bo.format.empty() ? "obj" : bo.format[0] == '.' ? bo.format.substr(1) : bo.format;
  bool known = chibi::io::is_gltf_path("x." + ext);
  try {
    known = known || ((void)chibi::io::format_from_path("x." + ext), true);
  } catch (const chibi::Error&) {}
  if (!known)
    chibi::fail(chibi::ErrorCode::invalid_argument, "chibify",
                "--format expects obj, off, ply, stl, glb or gltf, got '", bo.format, "'");
  const bd::CommandLine cl = bd::split_command_line(argc, argv, tool.flags);
  std::size_t ignored = 0;
  const std::vector<std::string> names = bd::list_inputs(bo.in_dir, tool, ignored);
  const auto plan = [&](const std::string& name) {
    bd::Character c;
    c.input = (fs::path(bo.in_dir) / name).string();
    c.stem = fs::path(name).stem().string();
    c.names.push_back(c.stem + "." + ext);
    for (const auto& [flag, suffix] : cl.suffixes) {
      if (flag == "--report") c.report = static_cast<int>(c.names.size());
      c.names.push_back(c.stem + suffix);
    }
    return c;
  };
  // a character whose paths collide with no file: what is wrong with it is wrong for every character
  bd::Character probe = plan(".chibify-batch-probe");
  probe.input = (fs::path(bo.in_dir) / ".chibify-batch-probe" / "input.obj").string();
  tool.check(bd::character_args(cl, probe, bo.in_dir));
  std::error_code ec;
  if (fs::exists(bo.out_dir, ec) && !fs::is_directory(bo.out_dir, ec))
    chibi::fail(chibi::ErrorCode::io_error, "chibify", "-o: '", bo.out_dir,
                "' is not a folder (with --batch, -o names one)");

  // === The plan: OUT_DIR, the staging folder, each character's checks
  fs::create_directories(bo.out_dir, ec);
  if (ec)
    chibi::fail(chibi::ErrorCode::io_error, "chibify", "-o: cannot create the folder '", bo.out_dir,
                "': ", ec.message());
  bd::install_signal_handlers();  // from here on a signal ends the batch cleanly (see the end)
  std::string tmpl = (fs::path(bo.out_dir) / ".chibify-batch-XXXXXX").string();
  if (!::mkdtemp(tmpl.data()))
    chibi::fail(chibi::ErrorCode::io_error, "chibify", "-o: cannot create a folder in '", bo.out_dir,
                "': ", std::strerror(errno));
  const bd::FolderGuard staging{tmpl};
  std::vector<bd::Character> chars;
  for (const auto& name : names) {
    chars.push_back(plan(name));
    try {
      tool.check(bd::character_args(cl, chars.back(), bo.out_dir));
    } catch (const std::exception& e) {
      chars.back().refused = error_line(e.what());
    }
  }
  bd::refuse_collisions(chars, bo.out_dir);

  // === The run: up to `jobs` children, lines in input order
  const int cores = chibi::thread_count();
  const int jobs = std::max(1, std::min({bo.jobs > 0 ? bo.jobs : cores, bd::kMaxJobs, static_cast<int>(chars.size())}));
  bool search_path = false;
  const std::string exe = bd::own_executable(argv[0], search_path);
  std::vector<int> slot_of(chars.size(), -1);
  std::size_t next = 0, printed = 0;
  int running = 0;
  while (printed < chars.size()) {
    while (!bd::stop_signal && running < jobs && next < chars.size()) {
      bd::Character& c = chars[next];
      const std::size_t k = next++;
      if (!c.refused.empty()) {
        c.done = true;
        continue;
      }
      c.staging = fs::path(tmpl) / std::to_string(k);
      fs::create_directories(c.staging / "out", ec);
      auto args = bd::character_args(cl, c, c.staging / "out");
      if (c.report < 0) args.insert(args.end(), {"--report", (c.staging / "report.json").string()});
      if (!cl.threads) args.insert(args.end(), {"--threads", std::to_string(std::max(1, cores / jobs))});
      args.push_back("--quiet");
      if (ec || !bd::spawn(c, exe, search_path, argv[0], args, c.error)) {
        if (ec) c.error = "chibify --batch: cannot create '" + c.staging.string() + "': " + ec.message();
        c.done = true;
        continue;
      }
      c.ran = true;
      int slot = 0;
      while (bd::running_pids[slot] > 0) ++slot;
      bd::running_pids[slot] = c.pid;
      slot_of[k] = slot;
      ++running;
      if (bd::stop_signal) ::kill(c.pid, bd::stop_signal);  // the signal came before its pid was known
    }
    for (; printed < chars.size() && chars[printed].done; ++printed)
      std::cout << bd::line(chars[printed]) << std::flush;
    if (printed == chars.size() || running == 0) break;  // all done, or stopped by a signal
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      chibi::fail(chibi::ErrorCode::io_error, "chibify", "--batch: waitpid: ", std::strerror(errno));
    }
    for (std::size_t k = 0; k < chars.size(); ++k)
      if (chars[k].ran && !chars[k].done && chars[k].pid == pid) {
        bd::running_pids[slot_of[k]] = 0;
        --running;
        bd::finish(chars[k], status, bo.out_dir);
        std::error_code ignore;
        fs::remove_all(chars[k].staging, ignore);
      }
  }
  if (const int sig = bd::stop_signal) {  // every child has ended: clean up, then end as the signal would
    std::error_code ignore;
    fs::remove_all(tmpl, ignore);
    ::signal(sig, SIG_DFL);
    ::raise(sig);
  }
  std::cout << bd::summary(chars, ignored, jobs, chibi::elapsed_ms(t_start)) << std::flush;
  return std::all_of(chars.begin(), chars.end(), [](const bd::Character& c) { return c.ok; }) ? 0 : 1;
}

}  // namespace chibify
