#include "pupilxt/io.hpp"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <cerrno>
#include <cstring>
#include <random>
#include <sstream>
#include <system_error>
#include <unordered_set>

#include <fcntl.h>
#include <omp.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include "pupilxt/version.hpp"

namespace pupilxt {

namespace {
std::string compose(const std::string& field, const std::string& problem, const std::string& accepted) {
  std::string message = field + ": " + problem;
  if (!accepted.empty()) message += " (accepted: " + accepted + ")";
  return message;
}
}  // namespace

InputError::InputError(const std::string& field, const std::string& problem, const std::string& accepted)
    : std::invalid_argument(compose(field, problem, accepted)), field_(field), problem_(problem) {}

OutputError::OutputError(const std::string& path, const std::string& problem)
    : std::runtime_error(path + ": " + problem), path_(path) {}

ResourceError::ResourceError(const std::string& field, const std::string& problem, const std::string& remedy)
    : std::runtime_error(field + ": " + problem + (remedy.empty() ? "" : " (" + remedy + ")")), field_(field) {}

nlohmann::json document_head(const std::string& command, const nlohmann::json& query) {
  return {{"schema_version", kSchemaVersion},
          {"program", {{"name", "pupilxt"}, {"version", kVersion}}},
          {"command", command},
          {"query", query}};
}

namespace fs = std::filesystem;

namespace {

std::string reason(int error) { return error != 0 ? std::strerror(error) : "unknown reason"; }

// Characters no other process can guess: the O_EXCL open below would fail on a planted name
// anyway, but a guessable one would let another account make every write fail.
std::string random_suffix() {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789";
  unsigned char bytes[12];
  if (::getrandom(bytes, sizeof bytes, 0) != static_cast<ssize_t>(sizeof bytes)) {
    std::random_device device;  // getrandom is missing only on very old kernels
    for (auto& b : bytes) b = static_cast<unsigned char>(device());
  }
  std::string suffix;
  for (unsigned char b : bytes) suffix += kAlphabet[b % (sizeof kAlphabet - 1)];
  return suffix;
}

// The others' write bit off, even under umask 0: a cache shared on a cluster must not be
// writable by every account. Through the descriptor, so no name is looked up again.
void drop_others_write(int fd) {
  struct stat s{};
  if (::fstat(fd, &s) == 0) (void)::fchmod(fd, s.st_mode & 07777 & ~static_cast<mode_t>(S_IWOTH));
}

// A new, empty file beside `path` that this call alone created: O_EXCL fails on any existing
// name (a planted file or symlink) instead of opening it, O_NOFOLLOW refuses a link. Returns
// the open descriptor; OutputError naming `path` when the folder does not take a new file.
int create_temporary(const fs::path& path, fs::path& temporary) {
  for (int attempt = 0; attempt < 100; ++attempt) {
    temporary = path;
    temporary += ".tmp." + random_suffix();
    const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
    if (fd >= 0) {
      drop_others_write(fd);
      return fd;
    }
    if (errno != EEXIST) {
      throw OutputError(path.string(),
                        "cannot be written: " + reason(errno) + " (the folder must exist and be writable)");
    }
  }
  throw OutputError(path.string(), "cannot be written: no free temporary name beside it");
}

// All of `text` to `fd`, then close: the errno of the first failure (a full disk shows in
// write or close), 0 when the file is whole.
int write_all_and_close(int fd, const std::string& text) {
  std::size_t done = 0;
  int error = 0;
  while (done < text.size() && error == 0) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n > 0) done += static_cast<std::size_t>(n);
    else if (n == 0) error = EIO;  // no progress: never loop on it
    else if (errno != EINTR) error = errno;
  }
  if (::close(fd) != 0 && error == 0) error = errno;
  return error;
}

// `text` in a new temporary file beside `path`, returned; OutputError (naming `path`) and
// nothing left when it fails.
fs::path write_temporary(const fs::path& path, const std::string& text) {
  fs::path temporary;
  const int fd = create_temporary(path, temporary);
  if (const int error = write_all_and_close(fd, text)) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw OutputError(path.string(), "write failed: " + reason(error));
  }
  return temporary;
}

// What stands at `path`: 0 when nothing does, else the st_mode of what a symlink points to
// (S_IFLNK for a dangling one, which a rename simply replaces).
mode_t kind_at(const fs::path& path) {
  struct stat s{};
  if (::lstat(path.c_str(), &s) != 0) return 0;
  if (!S_ISLNK(s.st_mode)) return s.st_mode;
  return ::stat(path.c_str(), &s) == 0 ? s.st_mode : S_IFLNK;
}

// Where a file written at `path` lands: a symlink there is followed, as `>` in a shell follows it,
// under the kernel's protected_symlinks rule: in a sticky world-writable folder (/tmp) only a link
// that this account or the folder's owner made, so another account's planted link never turns
// this run's output into a write onto its target.
fs::path output_target(const fs::path& path) {
  fs::path at = path;
  for (int hop = 0; hop < 40; ++hop) {
    struct stat link{};
    if (::lstat(at.c_str(), &link) != 0 || !S_ISLNK(link.st_mode)) return at;
    const fs::path folder = at.has_parent_path() ? at.parent_path() : fs::path(".");
    struct stat owner{};
    const bool shared = ::stat(folder.c_str(), &owner) == 0 && (owner.st_mode & S_ISVTX) && (owner.st_mode & S_IWOTH);
    if (shared && link.st_uid != ::geteuid() && link.st_uid != owner.st_uid)
      throw OutputError(path.string(), "is a symlink that another account owns in a shared folder: not followed "
                                       "(remove it, or choose another name)");
    std::error_code error;
    const fs::path next = fs::read_symlink(at, error);
    if (error) throw OutputError(path.string(), "cannot be followed: " + error.message());
    at = next.is_absolute() ? next : folder / next;
  }
  throw OutputError(path.string(), "cannot be followed: more than 40 symlinks");
}

// The deepest of `path` and its ancestors that exists ("/" at worst): a folder output's missing
// folders are created on commit, so its temporary folder goes there, on the same file system.
fs::path deepest_existing(fs::path path) {
  while (kind_at(path) == 0 && path.has_relative_path()) path = path.parent_path();
  return path;
}

// A new private (0700) folder near `folder` (an absolute path), made by mkdtemp: nobody else can
// enter it while the pictures are written, whatever names they have.
fs::path create_temporary_folder(const fs::path& folder) {
  std::string name = (deepest_existing(folder.parent_path()) / folder.filename()).string() + ".tmp.XXXXXX";
  if (!::mkdtemp(name.data()))
    throw OutputError(folder.string(), "cannot be written: " + reason(errno) + " (the folder must exist and be writable)");
  return name;
}

void move_into_place(const fs::path& temporary, const fs::path& path) {
  std::error_code error;
  fs::rename(temporary, path, error);
  if (error) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw OutputError(path.string(), "cannot be replaced: " + error.message());
  }
}

// Why `path` cannot take a file (want_folder: a folder) of ours, or "" when it can.
std::string unfit_target(const fs::path& path, bool want_folder) {
  const mode_t mode = kind_at(path);
  if (mode == 0) return "";
  if (want_folder) return S_ISDIR(mode) ? "" : "is not a folder";
  if (S_ISREG(mode) || S_ISLNK(mode)) return "";
  if (S_ISDIR(mode)) return "is a folder, not a regular file";
  return "is a device, FIFO or socket, not a regular file";
}

// Throws when a rename of a file onto `path` (folder: a merge into it) would fail. Devices and
// FIFOs are the user's outputs' business (check_outputs, before the run); a rename replaces
// them, as it must a damaged cache entry. Only a folder where a file goes, or the reverse, stops it.
void check_commit(const fs::path& path, bool folder) {
  struct stat s{};
  const mode_t mode = kind_at(path);
  if (folder && mode != 0 && !S_ISDIR(mode)) throw OutputError(path.string(), "cannot be replaced: is not a folder");
  if (!folder && ::lstat(path.c_str(), &s) == 0 && S_ISDIR(s.st_mode))
    throw OutputError(path.string(), "cannot be replaced: is a folder, not a regular file");
}

// Every file and folder under `from` fits at the same place under `to`: checked before the
// first rename, so a file where a folder goes (or the reverse) fails the batch untouched.
void check_merge(const fs::path& from, const fs::path& to) {
  check_commit(to, true);
  for (const auto& entry : fs::directory_iterator(from)) {
    const fs::path target = to / entry.path().filename();
    if (entry.is_directory()) check_merge(entry.path(), target);
    else check_commit(target, false);
  }
}

// Every file under `from` moved to the same place under `to` (folders created, files replaced).
// cfitsio created the files with the umask's permissions: others' write goes before the move (by
// name, safely: nobody else can enter the private temporary folder).
void merge_folder(const fs::path& from, const fs::path& to) {
  create_folders(to);
  for (const auto& entry : fs::directory_iterator(from)) {
    const fs::path target = to / entry.path().filename();
    if (entry.is_directory()) {
      merge_folder(entry.path(), target);
      continue;
    }
    std::error_code ignored;
    fs::permissions(entry.path(), fs::perms::others_write, fs::perm_options::remove, ignored);
    move_into_place(entry.path(), target);
  }
}
}  // namespace

void create_folders(const std::filesystem::path& folder, const std::string& what) {
  std::error_code error;
  // create_directories honours umask 0: the folder it made loses the others' write bit.
  if (fs::create_directories(folder, error))
    fs::permissions(folder, fs::perms::others_write, fs::perm_options::remove, error);
  if (error || !fs::is_directory(folder))
    throw OutputError(folder.string(), "cannot create the " + what + (error ? ": " + error.message() : ""));
}

std::string json_text(const nlohmann::json& document, int indent) {
  return document.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

void write_text_atomically(const std::filesystem::path& path, const std::string& text) {
  OutputBatch batch;
  batch.stage(path, text);
  batch.commit();
}

OutputBatch::~OutputBatch() { discard(); }

void OutputBatch::discard() noexcept {
  std::error_code ignored;
  for (const auto& file : files_) std::filesystem::remove(file.first, ignored);
  for (const auto& folder : folders_) std::filesystem::remove_all(folder.first, ignored);
  files_.clear();
  folders_.clear();
}

void OutputBatch::stage(const std::filesystem::path& path, const std::string& text) {
  try {
    const fs::path target = output_target(path);
    files_.emplace_back(write_temporary(target, text), target);
  } catch (...) {
    discard();
    throw;
  }
}

void OutputBatch::stage_json(const std::filesystem::path& path, const nlohmann::json& document) {
  stage(path, json_text(document, 2) + "\n");
}

void OutputBatch::stage_folder(const std::filesystem::path& folder, const std::function<void(const std::string&)>& write) {
  std::filesystem::path absolute = std::filesystem::absolute(folder).lexically_normal();
  if (!absolute.has_filename()) absolute = absolute.parent_path();
  try {
    folders_.emplace_back(create_temporary_folder(absolute), folder);
    write(folders_.back().first.string());
  } catch (...) {
    discard();
    throw;
  }
}

void OutputBatch::commit() {
  try {
    for (const auto& [temporary, path] : files_) check_commit(path, false);
    for (const auto& [temporary, folder] : folders_) check_merge(temporary, folder);
    for (const auto& [temporary, path] : files_) move_into_place(temporary, path);
    for (const auto& [temporary, folder] : folders_) merge_folder(temporary, folder);
  } catch (...) {
    discard();
    throw;
  }
  std::error_code ignored;
  for (const auto& folder : folders_) std::filesystem::remove_all(folder.first, ignored);
  files_.clear();
  folders_.clear();
}

namespace {
// The folder a new file goes into must exist (a folder output's missing folders are created, under
// a folder): said before the run, not after it.
void check_folder_of(const OutputPath& output) {
  const fs::path parent = fs::absolute(output.path).parent_path();
  if (!S_ISDIR(kind_at(output.folder ? deepest_existing(parent) : parent)))
    throw OutputError(output.path, "cannot be written: No such file or directory (the folder must exist and be writable)");
}

fs::path resolved(const std::string& path) {
  std::error_code ignored;
  return fs::weakly_canonical(fs::absolute(path, ignored), ignored);
}
}  // namespace

void check_outputs(const std::vector<std::pair<std::string, std::string>>& inputs, const std::vector<OutputPath>& outputs) {
  for (std::size_t o = 0; o < outputs.size(); ++o) {
    const OutputPath& output = outputs[o];
    if (output.path.empty()) continue;
    if (!output.folder) (void)output_target(output.path);  // an unfollowable link: said before any work
    if (const std::string why = unfit_target(output.path, output.folder); !why.empty())
      throw InputError(output.flag, output.path + " " + why,
                       output.folder ? "a folder or a new name" : "a regular file or a new name");
    check_folder_of(output);
    const fs::path mine = resolved(output.path);
    for (const auto& [input_flag, input] : inputs)
      if (!input.empty() && resolved(input) == mine)
        throw InputError(output.flag, "is the same file as " + input_flag + " (writing it would destroy the input)",
                         "another file");
    for (std::size_t p = 0; p < o; ++p)
      if (!outputs[p].path.empty() && resolved(outputs[p].path) == mine)
        throw InputError(output.flag, "is the same file as " + outputs[p].flag, "another file");
  }
}

void write_json_atomically(const std::filesystem::path& path, const nlohmann::json& document) {
  write_text_atomically(path, json_text(document, 2) + "\n");
}

namespace {
constexpr const char* kReadable = "an existing readable JSON file";

// Why the open file `fd` is not one to read whole (limit bytes at most), or "".
std::string unfit_input(int fd, std::uintmax_t limit) {
  struct stat s{};
  if (::fstat(fd, &s) != 0) return "cannot be read: " + reason(errno);
  if (S_ISDIR(s.st_mode)) return "is a directory, not a file";
  if (!S_ISREG(s.st_mode)) return "is a device, FIFO or socket, not a regular file";
  if (static_cast<std::uintmax_t>(s.st_size) > limit)
    return "is " + std::to_string(s.st_size) + " bytes, more than the limit of " + std::to_string(limit);
  return "";
}

// The rest of `fd` appended to `text`; false and errno set on a read error or beyond `limit`
// bytes (a file that grew after fstat).
bool read_all(int fd, std::uintmax_t limit, std::string& text) {
  char buffer[65536];
  while (text.size() <= limit) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n == 0) return true;
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return false;
    text.append(buffer, static_cast<std::size_t>(n));
  }
  errno = EFBIG;
  return false;
}

// Thrown by the parser callback on a repeated key, carried out of nlohmann's parser.
struct RepeatedKey {
  std::string key;
};
}  // namespace

std::string read_text_file(const std::filesystem::path& path, std::uintmax_t limit) {
  // O_NONBLOCK: opening a FIFO with no writer returns at once (and is then refused as not a
  // regular file); for a regular file the flag changes nothing.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) throw InputError(path.string(), "cannot be opened: " + reason(errno), kReadable);
  std::string text, why = unfit_input(fd, limit);
  if (why.empty() && !read_all(fd, limit, text)) why = "cannot be read: " + reason(errno);
  ::close(fd);
  if (!why.empty()) throw InputError(path.string(), why, kReadable);
  return text;
}

nlohmann::json parse_json_strictly(const std::string& text, const std::string& where) {
  // nlohmann keeps the last of repeated keys; a file saying two things is refused instead. The
  // keys of every object being read, innermost last.
  std::vector<std::unordered_set<std::string>> open;
  const nlohmann::json::parser_callback_t callback = [&open](int, nlohmann::json::parse_event_t event,
                                                             nlohmann::json& parsed) {
    using Event = nlohmann::json::parse_event_t;
    if (event == Event::object_start) open.emplace_back();
    else if (event == Event::object_end) open.pop_back();
    else if (event == Event::key && !open.back().insert(parsed.get<std::string>()).second)
      throw RepeatedKey{parsed.get<std::string>()};
    return true;
  };
  try {
    return nlohmann::json::parse(text, callback);
  } catch (const RepeatedKey& repeated) {
    throw InputError(where, "has the key '" + repeated.key + "' twice in one object", "a JSON document, each key once");
  } catch (const nlohmann::json::exception& error) {
    // parse_error, and out_of_range for numbers beyond a double (1e999).
    std::string what = error.what();
    throw InputError(where, "is not valid JSON: " + what.substr(what.find(':') + 1), "a JSON document");
  }
}

nlohmann::json read_json_file(const std::filesystem::path& path, std::uintmax_t limit) {
  return parse_json_strictly(read_text_file(path, limit), path.string());
}

std::uint64_t fnv1a_64(std::string_view text) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char ch : text) h = (h ^ ch) * 1099511628211ULL;
  return h;
}

double parse_real(const std::string& text, const std::string& field, const std::string& accepted) {
  std::string lower;
  for (char c : text) lower += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (lower == "inf" || lower == "+inf" || lower == "infinity" || lower == "+infinity")
    return std::numeric_limits<double>::infinity();
  // strtod would also read "nan", hex floats and leading blanks: only plain decimals pass.
  const bool plain = !text.empty() && text.find_first_not_of("0123456789+-.eE") == std::string::npos;
  if (plain) {
    errno = 0;
    char* end = nullptr;
    const double value = std::strtod(text.c_str(), &end);
    if (end == text.c_str() + text.size() && errno != ERANGE) return value;
  }
  throw InputError(field, "'" + text + "' is not a number", accepted);
}

double real_from_json(const nlohmann::json& value, const std::string& field, const std::string& accepted) {
  if (value.is_number()) return value.get<double>();
  if (value.is_string()) return parse_real(value.get<std::string>(), field, accepted);
  throw InputError(field, "must be a number", accepted);
}

nlohmann::json real_to_json(double value) {
  if (is_infinite(value)) return "inf";
  return value;
}

long long integer_from_json(const nlohmann::json& value, const std::string& field, long long lo, long long hi,
                            const std::string& accepted_text) {
  const std::string accepted =
      accepted_text.empty() ? "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]" : accepted_text;
  if (value.is_number_unsigned()) {
    const auto v = value.get<std::uint64_t>();
    if (v > static_cast<std::uint64_t>(hi)) throw InputError(field, "out of range", accepted);
    return static_cast<long long>(v);
  }
  if (!value.is_number_integer()) throw InputError(field, "must be an integer", accepted);
  const long long v = value.get<long long>();
  if (v < lo || v > hi) throw InputError(field, "out of range", accepted);
  return v;
}

bool boolean_from_json(const nlohmann::json& value, const std::string& field) {
  if (!value.is_boolean()) throw InputError(field, "must be true or false", "true, false");
  return value.get<bool>();
}

int threads_used(int threads_given) { return threads_given > 0 ? threads_given : std::max(1, omp_get_max_threads()); }

}  // namespace pupilxt
