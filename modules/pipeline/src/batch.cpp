#include "volmesh/pipeline/batch.hpp"

#include <fcntl.h>
#include <fnmatch.h>
#include <signal.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include "volmesh/core/error.hpp"
#include "volmesh/core/input_file.hpp"
#include "volmesh/core/parallel.hpp"
#include "volmesh/core/sha256.hpp"
#include "volmesh/mesh_io/mesh_io.hpp"
#include "volmesh/mesh_io/report.hpp"
#include "volmesh/pipeline/console.hpp"

namespace volmesh {

namespace fs = std::filesystem;

namespace {

// One CSV record: fields split at commas outside double quotes; "" inside quotes is a quote.
std::vector<std::string> csv_fields(const std::string& line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        fields.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        fields.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.emplace_back();
    } else if (c != '\r') {
      fields.back() += c;
    }
  }
  for (std::string& f : fields) {
    const auto first = f.find_first_not_of(" \t"), last = f.find_last_not_of(" \t");
    f = first == std::string::npos ? "" : f.substr(first, last - first + 1);
  }
  return fields;
}

std::string lower_case(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

// Why `id` cannot name a case's folder inside the output folder, or empty if it can. Only letters, digits,
// '.', '_', '-' (no '/', no "..", no control bytes: the folder stays inside the output folder and the name
// prints safely); not hidden (the run's temporaries are .tmp-*); not the run's own summary.csv and
// summary.json, nor their stem "summary" (a case folder there breaks the summary, or passes for it).
std::string case_id_problem(const std::string& id) {
  const bool allowed = !id.empty() && std::all_of(id.begin(), id.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-';
  });
  if (!allowed) return "case_id \"" + printable_excerpt(id) + "\" must be letters, digits, '.', '_' or '-'";
  if (id.front() == '.') return "case_id " + id + " must not start with '.'";
  constexpr std::size_t kMaxName = 255;  // NAME_MAX: the id is a folder's name
  if (id.size() > kMaxName) return "case_id " + printable_excerpt(id) + " is longer than " + std::to_string(kMaxName) + " characters";
  const std::string lower = lower_case(id);
  if (lower == "summary" || lower == "summary.csv" || lower == "summary.json")
    return "case_id " + id + " is taken by the run's summary (summary.csv and summary.json in the output folder)";
  return "";
}

// Case ids seen so far, by their folder names as a case-insensitive file system (a macOS or Windows share
// of the output folder) sees them: "P01" and "p01" would be one folder there.
class CaseIds {
 public:
  // Why `id` clashes with one seen before, or empty; `where` says where it came from, for a later clash.
  std::string clash(const std::string& id, const std::string& where) {
    const auto [it, added] = seen_.emplace(lower_case(id), std::pair{id, where});
    if (added) return "";
    if (it->second.first == id) return "case_id " + id + " appears twice (also " + it->second.second + ")";
    return "case_id " + id + " and " + it->second.first + " (" + it->second.second + ") differ only in letter case: one folder on a case-insensitive file system";
  }

 private:
  std::map<std::string, std::pair<std::string, std::string>> seen_;
};

// The first argument that sets an output or the report of `volmesh mesh` ("-o", "-oX", "--output[=X]",
// "--report[=X]"), or empty. Batch gives every case its outputs and report inside the case's folder; one
// given again in the options would have every case write the same file, each overwriting the last.
std::string output_argument(const std::vector<std::string>& args) {
  for (const std::string& a : args)
    if (a.rfind("-o", 0) == 0 || a == "--output" || a.rfind("--output=", 0) == 0 || a == "--report" || a.rfind("--report=", 0) == 0) return a;
  return "";
}

constexpr const char* kBatchSetsOutputs =
    "batch sets each case's outputs (volmesh batch -o NAME, written in the case's folder) and its report (report.json there)";

std::vector<std::string> split_spaces(const std::string& text) {
  std::istringstream in(text);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

std::string case_id_of(const std::string& name) {
  std::string lower = name;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (const char* ext : {".nii.gz", ".inr.gz", ".nii", ".nrrd", ".nhdr", ".mha", ".mhd", ".inr", ".vdb"}) {
    const std::size_t n = std::strlen(ext);
    if (lower.size() > n && lower.compare(lower.size() - n, n, ext) == 0) return name.substr(0, name.size() - n);
  }
  return name;
}

// What a completed case is keyed by: the input's content, the arguments and the output names. A rerun
// with any of them changed does the case again.
std::string case_key(const std::string& input_digest, const std::vector<std::string>& args, const std::vector<std::string>& outputs) {
  Sha256 h;
  h.update(input_digest);
  for (const auto* list : {&args, &outputs}) {
    h.update(std::string_view("\n", 1));
    for (const std::string& a : *list) {
      h.update(a);
      h.update(std::string_view("\0", 1));
    }
  }
  return h.hex();
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// The line that says what went wrong: the last "volmesh: ..." line of the log, else its last line.
std::string last_error_line(const fs::path& log) {
  std::istringstream in(read_text(log));
  std::string line, last, error;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    last = line;
    if (line.rfind("volmesh: error", 0) == 0 || line.rfind("volmesh: usage error", 0) == 0 || line.rfind("volmesh: internal error", 0) == 0) error = line;
  }
  return error.empty() ? last : error;
}

// Figures for the summary from a case's report.json; false if it is missing or unreadable. `input_sha256`,
// when given, receives the digest of the input the case read.
bool read_figures(const fs::path& report, BatchCaseResult& r, std::string* input_sha256 = nullptr) {
  try {
    const nlohmann::json j = nlohmann::json::parse(read_text(report));
    if (input_sha256) *input_sha256 = j.at("input_sha256").get<std::string>();
    r.vertices = j.at("vertices").get<std::int64_t>();
    r.tets = j.at("tets").get<std::int64_t>();
    r.min_dihedral_deg = j.at("quality").at("min_dihedral_deg").get<double>();
    r.max_dihedral_deg = j.at("quality").at("max_dihedral_deg").get<double>();
    r.valid = j.at("check").at("ok").get<bool>();
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

struct Running {
  std::size_t index;
  std::chrono::steady_clock::time_point start;
  bool timed_out = false;  // sent SIGTERM for exceeding the time limit (SIGKILL 10 s later)
};

std::string csv_quote(const std::string& field) {
  if (field.find_first_of(",\"\n") == std::string::npos) return field;
  std::string q = "\"";
  for (char c : field) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

// "12 s", "4.5 min", "2.1 h".
std::string duration_text(double seconds) {
  char text[32];
  if (seconds < 90) {
    std::snprintf(text, sizeof text, "%.0f s", seconds);
  } else if (seconds < 5400) {
    std::snprintf(text, sizeof text, "%.1f min", seconds / 60);
  } else {
    std::snprintf(text, sizeof text, "%.1f h", seconds / 3600);
  }
  return text;
}

// The run's summaries. Written again as each case starts and ends, so that a batch killed half-way still
// has them: a case without a result yet is "running" (its process was started) or "pending".
void write_summaries(const fs::path& out, const BatchResult& result, const std::vector<bool>& started) {
  std::ostringstream csv;
  csv << "case_id,input,status,exit_code,seconds,vertices,tets,min_dihedral_deg,max_dihedral_deg,valid,error\n";
  nlohmann::ordered_json cases = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < result.cases.size(); ++i) {
    BatchCaseResult c = result.cases[i];
    if (c.status.empty()) c.status = started[i] ? "running" : "pending";
    csv << csv_quote(c.id) << ',' << csv_quote(c.input) << ',' << c.status << ',' << c.exit_code << ',' << c.seconds << ',' << c.vertices << ','
        << c.tets << ',' << c.min_dihedral_deg << ',' << c.max_dihedral_deg << ',' << (c.valid ? "yes" : "no") << ',' << csv_quote(c.error) << '\n';
    cases.push_back({{"case_id", c.id}, {"input", c.input}, {"status", c.status}, {"exit_code", c.exit_code}, {"seconds", c.seconds},
                     {"vertices", c.vertices}, {"tets", c.tets}, {"min_dihedral_deg", c.min_dihedral_deg},
                     {"max_dihedral_deg", c.max_dihedral_deg}, {"valid", c.valid}, {"error", c.error}});
  }
  nlohmann::ordered_json j;
  j["ok"] = result.ok;
  j["skipped"] = result.skipped;
  j["failed"] = result.failed;
  j["interrupted"] = result.interrupted;
  j["cases"] = cases;
  write_text_file(out / "summary.csv", csv.str());
  write_text_file(out / "summary.json", j.dump(2) + "\n");
}

}  // namespace

std::vector<BatchCase> read_manifest(const fs::path& csv) {
  check_input_file(csv);
  std::ifstream in(csv);
  if (!in) throw Error(ErrorCode::NoInput, csv.string() + ": cannot read the manifest");
  std::string line;
  std::vector<std::string> header;
  int number = 0;
  while (header.empty() && std::getline(in, line)) {
    // The UTF-8 byte order mark that spreadsheet programs (Excel's "CSV UTF-8") put before the header.
    if (number == 0 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
    ++number;
    if (line.find_first_not_of(" \t\r") != std::string::npos && line[line.find_first_not_of(" \t")] != '#') header = csv_fields(line);
  }
  const auto column = [&](const char* name) { return std::find(header.begin(), header.end(), name) - header.begin(); };
  const std::size_t id_col = static_cast<std::size_t>(column("case_id")), input_col = static_cast<std::size_t>(column("input"));
  if (id_col >= header.size() || input_col >= header.size())
    throw Error(ErrorCode::BadData, csv.string() + ":" + std::to_string(number) + ": the header must name columns case_id and input");
  std::vector<BatchCase> cases;
  CaseIds ids;
  while (std::getline(in, line)) {
    ++number;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    const std::vector<std::string> fields = csv_fields(line);
    const std::string where = csv.string() + ":" + std::to_string(number) + ": ";
    if (fields.size() != header.size())
      throw Error(ErrorCode::BadData, where + std::to_string(fields.size()) + " fields, the header has " + std::to_string(header.size()));
    BatchCase c;
    c.id = fields[id_col];
    if (const std::string problem = case_id_problem(c.id); !problem.empty()) throw Error(ErrorCode::BadData, where + problem);
    if (const std::string clash = ids.clash(c.id, "line " + std::to_string(number)); !clash.empty()) throw Error(ErrorCode::BadData, where + clash);
    if (fields[input_col].empty()) throw Error(ErrorCode::BadData, where + "no input");
    c.input = fs::path(fields[input_col]).is_absolute() ? fs::path(fields[input_col]) : csv.parent_path() / fields[input_col];
    for (std::size_t k = 0; k < header.size(); ++k) {
      if (k == id_col || k == input_col || fields[k].empty() || fields[k] == "false") continue;
      if (header[k] == "options") {
        for (const std::string& w : split_spaces(fields[k])) c.args.push_back(w);
        continue;
      }
      std::string flag = "--" + header[k];
      std::replace(flag.begin(), flag.end(), '_', '-');
      c.args.push_back(flag);
      if (fields[k] != "true") c.args.push_back(fields[k]);
    }
    if (const std::string arg = output_argument(c.args); !arg.empty())
      throw Error(ErrorCode::BadData, where + "option " + arg + " is not for a case: " + kBatchSetsOutputs);
    cases.push_back(std::move(c));
  }
  if (cases.empty()) throw Error(ErrorCode::BadData, csv.string() + ": no case listed");
  return cases;
}

std::vector<BatchCase> scan_folder(const fs::path& folder, const std::vector<std::string>& patterns) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw Error(ErrorCode::NoInput, folder.string() + ": no such folder");
  std::vector<fs::path> found;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    const std::string name = entry.path().filename().string();
    for (const std::string& pattern : patterns)
      if (fnmatch(pattern.c_str(), name.c_str(), 0) == 0) {
        found.push_back(entry.path());
        break;
      }
  }
  if (ec) throw Error(ErrorCode::NoInput, folder.string() + ": cannot list: " + ec.message());
  std::sort(found.begin(), found.end());
  std::vector<BatchCase> cases;
  CaseIds ids;
  for (const fs::path& p : found) {
    BatchCase c{case_id_of(p.filename().string()), p, {}};
    const std::string shown = printable_excerpt(p.string(), 1000);
    if (const std::string problem = case_id_problem(c.id); !problem.empty()) throw Error(ErrorCode::BadData, shown + ": its name makes no valid case id: " + problem);
    if (const std::string clash = ids.clash(c.id, "from " + p.filename().string()); !clash.empty()) throw Error(ErrorCode::BadData, shown + ": " + clash);
    cases.push_back(std::move(c));
  }
  if (cases.empty()) throw Error(ErrorCode::BadData, folder.string() + ": no file matches the patterns");
  return cases;
}

BatchResult run_batch(const std::vector<BatchCase>& cases, const BatchOptions& options, Reporter& reporter) {
  if (options.jobs < 1) throw Error(ErrorCode::InvalidArgument, "jobs", std::to_string(options.jobs) + " must be >= 1");
  if (!(options.timeout_s >= 0)) throw Error(ErrorCode::InvalidArgument, "timeout_s", "must be >= 0 seconds");
  if (options.outputs.empty()) throw Error(ErrorCode::InvalidArgument, "batch: no output name");
  // A case is done when its outputs exist; a pattern's files are only known once its labels are.
  for (const std::string& name : options.outputs)
    if (is_surface_pattern(name))
      throw Error(ErrorCode::InvalidArgument, "batch: output " + name + " is a surface pattern ({label}, {name}): batch needs each case's output files by name");
  if (const std::string arg = output_argument(options.args); !arg.empty())
    throw Error(ErrorCode::InvalidArgument, "batch: " + arg + " among the options for every case would have each case write the same file: " + kBatchSetsOutputs);
  CaseIds ids;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    if (const std::string problem = case_id_problem(cases[i].id); !problem.empty()) throw Error(ErrorCode::InvalidArgument, "batch: " + problem);
    if (const std::string clash = ids.clash(cases[i].id, "case " + std::to_string(i + 1)); !clash.empty()) throw Error(ErrorCode::InvalidArgument, "batch: " + clash);
  }
  std::error_code ec;
  fs::create_directories(options.out, ec);
  if (!fs::is_directory(options.out)) throw Error(ErrorCode::CannotCreateOutput, options.out.string() + ": cannot create the output folder");

  BatchResult result;
  result.cases.resize(cases.size());
  // Each case's arguments, and its completion key once its input digest is known.
  std::vector<std::vector<std::string>> case_args(cases.size());
  std::vector<std::size_t> pending;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const BatchCase& c = cases[i];
    BatchCaseResult& r = result.cases[i];
    r.id = c.id;
    r.input = c.input.string();
    case_args[i] = c.args;
    case_args[i].insert(case_args[i].end(), options.args.begin(), options.args.end());
    // A case with a completion record is checked against its input's digest now. One without is run, and
    // its own process computes the digest (in its report, read back for the record): each input is read
    // for its digest once per run, not twice (a DICOM series of 1,000 files was).
    const fs::path dir = options.out / c.id;
    bool complete = fs::exists(dir / "done.json") && fs::exists(dir / "report.json");
    for (const std::string& name : options.outputs) complete = complete && fs::exists(dir / name);
    if (complete) {
      try {
        const std::string key = case_key(sha256_of_path(c.input), case_args[i], options.outputs);
        const nlohmann::json done = nlohmann::json::parse(read_text(dir / "done.json"));
        complete = done.at("key").get<std::string>() == key && read_figures(dir / "report.json", r);
      } catch (const std::exception&) {
        complete = false;  // an unreadable input or record: the case's own process will say what is wrong
      }
    }
    if (complete) {
      r.status = "skipped";
      ++result.skipped;
    } else {
      pending.push_back(i);
    }
  }

  const int threads_per_case = options.threads_per_case > 0 ? options.threads_per_case : std::max(1, resolve_threads(0) / options.jobs);
  std::map<pid_t, Running> running;
  std::vector<bool> started(cases.size(), false);
  std::size_t next = 0, finished = 0;
  const std::size_t to_run = pending.size();
  const auto run_start = std::chrono::steady_clock::now();
  bool forwarded = false;
  // The overall line beside the bar (finished / to run): done, failed, running, and the time left at the
  // pace so far (the time since the first case started over the cases finished; jobs in parallel included).
  const auto show_progress = [&] {
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - run_start).count();
    std::string line = std::to_string(result.ok) + " done, " + std::to_string(result.failed) + " failed, " + std::to_string(running.size()) + " running";
    if (finished > 0 && finished < to_run) line += ", ETA " + duration_text(elapsed / static_cast<double>(finished) * static_cast<double>(to_run - finished));
    reporter.progress("batch", static_cast<double>(finished) / static_cast<double>(std::max<std::size_t>(to_run, 1)), line);
  };
  if (options.write_summary) write_summaries(options.out, result, started);
  while (next < pending.size() || !running.empty()) {
    if (reporter.cancel_requested()) {
      result.interrupted = true;
      // The children share the terminal's process group and got Ctrl-C too; a SIGTERM sent to this
      // process alone (a scheduler's) is passed on so that they stop cleanly as well.
      if (!forwarded)
        for (const auto& [pid, job] : running) kill(pid, SIGTERM);
      forwarded = true;
    }
    while (!result.interrupted && next < pending.size() && static_cast<int>(running.size()) < options.jobs) {
      const std::size_t i = pending[next++];
      const BatchCase& c = cases[i];
      const fs::path dir = options.out / c.id;
      fs::create_directories(dir, ec);
      // A stale record must not outlive the outputs it vouched for; leftovers of a killed run go too.
      fs::remove(dir / "done.json", ec);
      for (const auto& entry : fs::directory_iterator(dir, ec))
        if (entry.path().filename().string().rfind(".tmp-", 0) == 0) fs::remove_all(entry.path(), ec);
      std::vector<std::string> argv = {options.volmesh.string(), "mesh", c.input.string()};
      for (const std::string& name : options.outputs) {
        argv.push_back("-o");
        argv.push_back((dir / name).string());
      }
      argv.push_back("--report");
      argv.push_back((dir / "report.json").string());
      argv.insert(argv.end(), c.args.begin(), c.args.end());
      argv.insert(argv.end(), options.args.begin(), options.args.end());
      if (std::none_of(case_args[i].begin(), case_args[i].end(), [](const std::string& a) { return a == "--threads" || a.rfind("--threads=", 0) == 0; })) {
        argv.push_back("--threads");
        argv.push_back(std::to_string(threads_per_case));
      }
      const std::string log = (dir / "log.txt").string();
      const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
      if (fd < 0) throw Error(ErrorCode::CannotCreateOutput, log + ": cannot create: " + std::strerror(errno));
      std::vector<char*> raw;
      for (std::string& a : argv) raw.push_back(a.data());
      raw.push_back(nullptr);
      // Nothing buffered may be written twice, by this process and by the copy.
      std::fflush(nullptr);
      const pid_t pid = fork();
      if (pid < 0) {
        close(fd);
        throw Error(ErrorCode::Temporary, std::string("batch: cannot start a process: ") + std::strerror(errno));
      }
      if (pid == 0) {
        dup2(fd, STDOUT_FILENO);
        dup2(fd, STDERR_FILENO);
        if (options.run_in_child) {
          int status = 70;
          try {
            status = options.run_in_child({argv.begin() + 1, argv.end()});
          } catch (...) {
            const char message[] = "volmesh: internal error: the case's process failed outside volmesh's error handling\n";
            (void)!write(STDERR_FILENO, message, sizeof message - 1);
          }
          std::fflush(nullptr);
          // Not exit(): this process's static objects and exit handlers are the batch's.
          _exit(status);
        }
        execv(raw[0], raw.data());
        const std::string message = "volmesh: error: cannot run " + argv[0] + ": " + std::strerror(errno) + "\n";
        (void)!write(STDERR_FILENO, message.data(), message.size());
        _exit(70);
      }
      close(fd);
      running[pid] = {i, std::chrono::steady_clock::now()};
      started[i] = true;
      if (options.write_summary) write_summaries(options.out, result, started);
      show_progress();
    }
    if (running.empty()) break;
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid < 0) {
      if (errno == EINTR) continue;  // a signal: look at the cancel request again
      throw Error(ErrorCode::Internal, std::string("batch: waitpid: ") + std::strerror(errno));
    }
    if (pid == 0) {
      // Nothing ended: enforce the time limit (SIGTERM lets the case stop cleanly; SIGKILL if it does not
      // within 10 s), then look again in a tenth of a second.
      const auto now = std::chrono::steady_clock::now();
      for (auto& [child, job] : running) {
        const double seconds = std::chrono::duration<double>(now - job.start).count();
        if (options.timeout_s > 0 && !job.timed_out && seconds > options.timeout_s) {
          kill(child, SIGTERM);
          job.timed_out = true;
        } else if (job.timed_out && seconds > options.timeout_s + 10) {
          kill(child, SIGKILL);
        }
      }
      show_progress();  // the console redraws it at most 10 times a second (a log every 10 s)
      timespec pause{0, 100'000'000};
      nanosleep(&pause, nullptr);
      continue;
    }
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const Running job = it->second;
    running.erase(it);
    const BatchCase& c = cases[job.index];
    BatchCaseResult& r = result.cases[job.index];
    const fs::path dir = options.out / c.id;
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - job.start).count();
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    std::string input_sha256;
    if (r.exit_code == 0 && read_figures(dir / "report.json", r, &input_sha256)) {
      nlohmann::ordered_json done;
      done["key"] = case_key(input_sha256, case_args[job.index], options.outputs);
      done["case_id"] = c.id;
      done["seconds"] = r.seconds;
      write_text_file(dir / "done.json", done.dump(2) + "\n");
      r.status = "ok";
      ++result.ok;
    } else {
      r.status = "failed";
      r.error = WIFSIGNALED(status) ? "killed by signal " + std::to_string(WTERMSIG(status)) + (WCOREDUMP(status) ? " (core dumped)" : "")
                                    : last_error_line(dir / "log.txt");
      if (r.exit_code == 0) r.error = "exit 0 but no readable report.json";
      if (job.timed_out) r.error = "timed out after " + std::to_string(static_cast<long long>(options.timeout_s)) + " s (--timeout)";
      ++result.failed;
    }
    ++finished;
    char seconds[32];
    std::snprintf(seconds, sizeof seconds, "%.1f s", r.seconds);
    reporter.log(LogLevel::Info, "[" + std::to_string(finished) + "/" + std::to_string(to_run) + "] " + c.id + ": " + r.status + ", " + seconds +
                                     (r.error.empty() ? "" : ": " + r.error));
    if (options.write_summary) write_summaries(options.out, result, started);
    show_progress();
  }
  for (BatchCaseResult& r : result.cases)
    if (r.status.empty()) r.status = "not run";  // interrupted before it started
  if (options.write_summary) write_summaries(options.out, result, started);
  return result;
}

}  // namespace volmesh
