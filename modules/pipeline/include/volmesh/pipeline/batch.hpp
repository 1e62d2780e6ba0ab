// `volmesh batch`: many cases, each meshed by its own `volmesh mesh` process, so one failing or crashing
// case never stops the others. Resumable: a case whose outputs exist and whose input digest and
// parameters match its completion record is skipped; a case killed half-way (even by kill -9) has no
// completion record and its outputs are never half written (they are renamed into place), so a rerun
// does it again.
//
// Layout of the output folder:
//   DIR/<case_id>/mesh.vtu (the outputs), report.json, log.txt (the case's stdout and stderr),
//   done.json (the completion record, written last); DIR/summary.csv and DIR/summary.json for the run,
//   rewritten (atomically) as each case starts and ends, so that a killed batch leaves one: a case without
//   a result there is "running" or "pending", and "not run" once the batch was interrupted.
// Each input is read for its digest once: a case's own process computes it (report.json's input_sha256,
// which the completion record's key is made from), and the batch reads an input only to check a finished
// case before skipping it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "volmesh/core/reporter.hpp"

namespace volmesh {

struct BatchCase {
  // A folder name: letters, digits, '.', '_', '-', not starting with '.', not "summary" (.csv, .json),
  // unique even ignoring letter case.
  std::string id;
  std::filesystem::path input;    // image file or DICOM folder
  std::vector<std::string> args;  // per-case options for `volmesh mesh` (before the run-wide ones)
};

// A CSV manifest with a header row. Columns "case_id" and "input" are required (input paths relative to
// the manifest's folder); an "options" column holds extra arguments separated by spaces; any other column
// X gives "--X VALUE" (underscores become dashes; "true" gives the bare flag, empty or "false" nothing).
// Quoted fields ("a, b") are allowed, and a UTF-8 byte order mark before the header. Throws NoInput /
// BadData naming the file and line: a FIFO or device for a manifest, a case id that cannot name its folder
// (BatchCase::id) or clashes with another's, and options that set an output or the report (-o, --report).
std::vector<BatchCase> read_manifest(const std::filesystem::path& csv);

// The images in a folder whose names match one of `patterns` ('*' and '?' wildcards, e.g. "*.nrrd"), in
// name order; the case id is the name without its image extension (.nii.gz, .inr.gz, ...).
std::vector<BatchCase> scan_folder(const std::filesystem::path& folder, const std::vector<std::string>& patterns);

struct BatchOptions {
  std::filesystem::path out;                 // the output folder (created)
  int jobs = 1;                              // cases run at once
  std::vector<std::string> args;             // options for every case's `volmesh mesh` (after per-case ones)
  std::vector<std::string> outputs = {"mesh.vtu"};  // file names inside each case folder
  std::filesystem::path volmesh;             // the volmesh executable to run for each case
  double timeout_s = 0;                      // a case running longer is stopped and marked failed (0: none)
  // False for one case of a run spread over jobs (a SLURM array task): the run's summaries are written by
  // a last `volmesh batch` over the whole manifest, which skips every finished case.
  bool write_summary = true;
  // When set, each case runs in a forked copy of this process, which calls run_in_child(args) (args: "mesh",
  // the input, its options, as for `volmesh`) and exits with what it returns, instead of executing
  // `volmesh` anew: a fresh start of the program (loading and relocating ITK, VTK, OpenVDB and GDCM) took
  // 0.15 s, half of a small case's time. A case is still its own process (a crash stays in it). The caller
  // must be single-threaded: only the forking thread exists in the copy.
  std::function<int(const std::vector<std::string>& args)> run_in_child;
  // Threads of each case when its options do not say (--threads): the cores this process may use over
  // `jobs`, at least 1 (cases side by side, each with every core, would spin against each other). 0: that
  // default; the output is the same for any count, so the completion key leaves it out.
  int threads_per_case = 0;
};

struct BatchCaseResult {
  std::string id, input, status;  // status: "ok", "skipped" (done before, unchanged), "failed", "not run"
  int exit_code = 0;              // of the case's process; 128 + N if killed by signal N
  double seconds = 0;
  std::int64_t vertices = 0, tets = 0;
  double min_dihedral_deg = 0, max_dihedral_deg = 0;
  bool valid = false;
  std::string error;  // the case's last error line
};

struct BatchResult {
  std::vector<BatchCaseResult> cases;
  int ok = 0, skipped = 0, failed = 0;
  bool interrupted = false;
};

// Runs the cases (ids are checked as read_manifest does; run-wide options that set an output or the
// report are refused: every case would write that one file), writes the summaries atomically as it goes,
// logs one line per finished case and reports progress as "N done, N failed, N running, ETA ...". Throws Error for a bad option or an output folder that cannot be made.
BatchResult run_batch(const std::vector<BatchCase>& cases, const BatchOptions& options, Reporter& reporter);

}  // namespace volmesh
