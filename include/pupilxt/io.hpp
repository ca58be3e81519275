#pragma once
// Input errors and safe output for every pupilxt module.
// Bad input is reported as an InputError naming the field and the accepted range; outputs are
// written to a temporary file in the same folder and renamed, so a reader never sees half a file.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace pupilxt {

// Thrown for any user input outside what pupilxt accepts. what() is one line:
// "<field>: <problem> (accepted: <range>)". The command line turns it into exit status 2.
class InputError : public std::invalid_argument {
 public:
  InputError(const std::string& field, const std::string& problem, const std::string& accepted = "");
  const std::string& field() const { return field_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string field_, problem_;
};

// Thrown when an output cannot be written (unwritable folder, full disk, failed rename): not the
// user's input at fault. The command line turns it into exit status 4. what() is one line.
class OutputError : public std::runtime_error {
 public:
  OutputError(const std::string& path, const std::string& problem);
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// Thrown when a run needs more memory than the limit (or the machine) allows. Exit status 5.
class ResourceError : public std::runtime_error {
 public:
  ResourceError(const std::string& field, const std::string& problem, const std::string& remedy = "");
  const std::string& field() const { return field_; }

 private:
  std::string field_;
};

// Thrown by a long run (simulate, evaluate, rank) stopped through its cancel flag; the finished
// bins are in the checkpoint, if one was given. The command line turns it into exit status 130.
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The version of every JSON document pupilxt writes (one envelope for every command).
inline constexpr int kSchemaVersion = 2;
// The head every document starts with: schema_version, program {name, version}, command, and the
// query echoed (what was asked, in beam diameters, so a document can be rerun from itself).
nlohmann::json document_head(const std::string& command, const nlohmann::json& query);

// +infinity, the spelling of "no stop" (beta = inf).
inline bool is_infinite(double value) { return std::isinf(value) && value > 0; }

// The threads a run uses for a requested count: "0 = all cores" means the OpenMP default, which
// honours OMP_NUM_THREADS and the CPU affinity mask (taskset, Slurm's --cpus-per-task), so a
// process under `OMP_NUM_THREADS=1 mpirun` runs one thread. The one rule for every verb.
int threads_used(int threads_given);

// The one reader of real numbers typed by a user (flags, config and conditions files): a decimal
// or exponent number, or infinity spelled inf, infinity, +inf (any case: Inf, INF, Infinity).
// Anything else, trailing characters included, is an InputError(field, ..., accepted).
double parse_real(const std::string& text, const std::string& field, const std::string& accepted);
// A JSON value as a real: a number, or a string that parse_real reads (so "inf" and "Inf" agree).
double real_from_json(const nlohmann::json& value, const std::string& field, const std::string& accepted);
// The one spelling pupilxt writes: a number, or "inf" for +infinity.
nlohmann::json real_to_json(double value);
// An estimate as written: the number, or null where it is not finite (no data: 0/0, a V^2 of 0).
inline nlohmann::json finite(double value) { return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(nullptr); }
// A JSON integer within [lo, hi] (no truncation of fractions or of values beyond the type);
// `accepted` is the error's range text ("" = "an integer in [lo, hi]").
long long integer_from_json(const nlohmann::json& value, const std::string& field, long long lo, long long hi,
                            const std::string& accepted = "");
// A JSON true/false.
bool boolean_from_json(const nlohmann::json& value, const std::string& field);

// Every output is written to a new temporary file beside its target, created by open(2) with
// O_CREAT|O_EXCL|O_NOFOLLOW under a random name (NAME.tmp.<12 random characters>): a file or
// symlink another account planted at any name is never opened, let alone followed. The file is
// never writable by others, even under umask 0 (a cache shared on a cluster), and is renamed onto
// its target only when whole.

// Writes `text` to `path` atomically (temporary file in the same folder, then rename).
// Throws OutputError(path, why) when the file cannot be written, the disk is full or the rename
// fails; no temporary file is left behind.
void write_text_atomically(const std::filesystem::path& path, const std::string& text);

// Pretty JSON (2-space indent, trailing newline) written atomically; OutputError as above.
void write_json_atomically(const std::filesystem::path& path, const nlohmann::json& document);

// The text of a document pupilxt writes: indent as nlohmann's dump(); a string that is not UTF-8
// (a path given as raw bytes) has its bad bytes replaced by U+FFFD instead of failing the write
// after the run.
std::string json_text(const nlohmann::json& document, int indent = -1);

// create_directories, but the folder it makes is never writable by others (umask 0 included);
// OutputError naming `folder` ("cannot create the <what>: why") when it cannot be made.
void create_folders(const std::filesystem::path& folder, const std::string& what = "folder");

// The outputs of one run, all or none. stage() writes a file to a temporary file beside it and
// stage_folder() a folder's files (FITS pictures) to a private temporary folder beside it;
// commit() checks every target (a file where a folder goes, or the reverse, fails it before any
// rename) and then moves them all into place. A failed stage or check (no such folder,
// permission, full disk) throws OutputError; then, as when the batch is destroyed before
// commit(), no temporary file is left and none of the outputs is touched.
class OutputBatch {
 public:
  OutputBatch() = default;
  OutputBatch(const OutputBatch&) = delete;
  OutputBatch& operator=(const OutputBatch&) = delete;
  ~OutputBatch();
  void stage(const std::filesystem::path& path, const std::string& text);
  void stage_json(const std::filesystem::path& path, const nlohmann::json& document);
  // write(temporary folder) puts the files; `folder` gets them on commit (sub-folders merged).
  void stage_folder(const std::filesystem::path& folder, const std::function<void(const std::string&)>& write);
  void commit();

 private:
  void discard() noexcept;
  std::vector<std::pair<std::filesystem::path, std::filesystem::path>> files_;    // temporary, final
  std::vector<std::pair<std::filesystem::path, std::filesystem::path>> folders_;  // temporary, final
};

// One output of a command: its flag, the path given ("" = not given), and whether it is a folder
// (--save-images) rather than a file.
struct OutputPath {
  std::string flag, path;
  bool folder = false;
};

// Checked before any work, so a run never computes for minutes and then cannot write:
// - an output must be absent, or a regular file (a folder output: a folder); a device, FIFO,
//   socket or folder, or a symlink to one, is an InputError naming the flag ("--json: /dev/null
//   is a device, FIFO or socket, not a regular file");
// - the folder an output goes into must exist (else OutputError, as the write would fail);
// - an output that is also an input, or two outputs that are one file, would clobber each other:
//   InputError naming the output's flag ("--json: is the same file as --config"). Names are
//   compared after resolving links and ".." (callers pass catalogue keys resolved to their file).
void check_outputs(const std::vector<std::pair<std::string, std::string>>& inputs, const std::vector<OutputPath>& outputs);

// Size limits of the files pupilxt reads (docs/reliability.md): a document a user writes
// (layout, config, conditions, candidates, target, array, catalogue entry) and a state file the
// program wrote (checkpoint, screening-cache entry).
inline constexpr std::uintmax_t kDocumentLimit = std::uintmax_t{64} << 20;  // 64 MiB
inline constexpr std::uintmax_t kStateLimit = std::uintmax_t{1} << 30;      // 1 GiB

// The one reader of input files: the whole of a regular file of at most `limit` bytes. Opened
// with O_NONBLOCK, so a FIFO without a writer is refused rather than waited on; a folder, device
// (/dev/zero), FIFO or socket, or a larger file, is an InputError naming the file.
std::string read_text_file(const std::filesystem::path& path, std::uintmax_t limit);

// Strict JSON from `text`: a key twice in one object is an InputError(where, ...), like any
// syntax error or a number beyond a double (1e999).
nlohmann::json parse_json_strictly(const std::string& text, const std::string& where);

// read_text_file and parse_json_strictly: InputError names the file and what is wrong with it.
nlohmann::json read_json_file(const std::filesystem::path& path, std::uintmax_t limit = kDocumentLimit);

// The 64-bit FNV-1a hash of `text`: a fixed, platform-independent fingerprint (cache file names,
// checkpoint checksums), not a cryptographic one.
std::uint64_t fnv1a_64(std::string_view text);

}  // namespace pupilxt
