// A main for the fuzz harnesses without libFuzzer, so that they build and run with GCC: runs
// LLVMFuzzerTestOneInput once on every file named (a folder: every regular file in it, in name
// order), then on N mutants of them made from a fixed seed, and fails when one input is slower
// than the limit. ctest runs it over fuzz/corpus/<harness> (label `fuzz`); in the sanitizer
// build, under ASan+UBSan, that is CI's short run of every harness: every past finding replayed
// and a few thousand mutants near the seeds, the same ones on every machine, so a red run is
// reproducible. Coverage-guided runs need libFuzzer (clang): scripts/fuzz.sh.
//   <harness>_replay [--timeout SECONDS] [--mutants N] [--seed S] [--from K] PATH...
// --from K runs only mutants K..N-1 (and no seed input): `--mutants 101 --from 100` reruns
// mutant 100 alone, as a long run reported it.
// Exit 0: every input ran within the limit; 1: one was slower; 2: bad arguments or no input. A
// crash, a sanitizer report or a broken promise (fuzz_common.h) aborts; the input is then saved
// as replay-crash-<harness>-<input> in the working folder and named on stderr; a slow one as
// replay-slow-<harness>-<input>.
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

#if defined(__SANITIZE_ADDRESS__)
// The limits scripts/fuzz.sh gives libFuzzer, as ASan options: one allocation over 256 MB is a
// finding (libFuzzer's -malloc_limit_mb), and a small quarantine keeps the process's memory
// down. ASAN_OPTIONS in the environment is read after these and wins where it names the same.
extern "C" const char* __asan_default_options() {
  return "max_allocation_size_mb=256:allocator_may_return_null=0:quarantine_size_mb=32";
}
#endif

extern "C" void __sanitizer_set_death_callback(void (*callback)(void)) __attribute__((weak));

namespace {

namespace fs = std::filesystem;

// The input being run, for the crash handlers: saved to a file before the process dies.
const std::vector<char>* g_input = nullptr;
char g_crash_path[256] = "";

void save_input() {
  static volatile std::sig_atomic_t saved = 0;
  if (g_input == nullptr || saved) return;
  saved = 1;
  const int fd = ::open(g_crash_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) return;
  const char* p = g_input->data();
  std::size_t left = g_input->size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n <= 0) break;
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  ::close(fd);
  const char note[] = "replay: the input that failed is saved as ";
  (void)!::write(2, note, sizeof note - 1);
  (void)!::write(2, g_crash_path, std::strlen(g_crash_path));
  (void)!::write(2, "\n", 1);
}

void on_signal(int sig) {
  save_input();
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

// One small random edit of `bytes`, as libFuzzer's simplest mutators make: a flipped bit, a
// byte set, inserted or erased, a piece copied elsewhere, or a number that parsers choke on.
void mutate(std::vector<char>& bytes, std::mt19937_64& rng) {
  auto below = [&](std::size_t n) { return n == 0 ? 0 : static_cast<std::size_t>(rng() % n); };
  static const char* const kNumbers[] = {"-1", "0", "1e9", "-1e300", "2147483648", "4294967295",
                                         "9223372036854775808", "nan", ".nan", "inf", "1e-320",
                                         "-0", "65536", "0x7fffffff"};
  switch (rng() % 6) {
    case 0:
      if (!bytes.empty()) bytes[below(bytes.size())] ^= static_cast<char>(1u << (rng() % 8));
      break;
    case 1:
      if (!bytes.empty()) bytes[below(bytes.size())] = static_cast<char>(rng());
      break;
    case 2:
      bytes.insert(bytes.begin() + static_cast<long>(below(bytes.size() + 1)),
                   static_cast<char>(rng()));
      break;
    case 3:
      if (!bytes.empty()) bytes.erase(bytes.begin() + static_cast<long>(below(bytes.size())));
      break;
    case 4:
      if (!bytes.empty() && bytes.size() < (1u << 16)) {
        const std::size_t from = below(bytes.size());
        const std::size_t len = 1 + below(std::min<std::size_t>(64, bytes.size() - from));
        const std::vector<char> piece(bytes.begin() + static_cast<long>(from),
                                      bytes.begin() + static_cast<long>(from + len));
        bytes.insert(bytes.begin() + static_cast<long>(below(bytes.size() + 1)), piece.begin(),
                     piece.end());
      }
      break;
    default: {
      const std::string number = kNumbers[rng() % std::size(kNumbers)];
      bytes.insert(bytes.begin() + static_cast<long>(below(bytes.size() + 1)), number.begin(),
                   number.end());
      break;
    }
  }
}

int usage(const char* why) {
  std::fprintf(stderr,
               "replay: %s (usage: replay [--timeout SECONDS] [--mutants N] [--seed S] [--from K] "
               "PATH...)\n",
               why);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  double limit_s = 1.0;  // libFuzzer's -timeout=1 in scripts/fuzz.sh
  unsigned long long mutants = 0, seed = 1, from = 0;
  std::vector<fs::path> inputs;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--timeout" || arg == "--mutants" || arg == "--seed" || arg == "--from") {
      if (++i == argc) return usage((arg + " needs a number").c_str());
      char* end = nullptr;
      if (arg == "--timeout") {
        limit_s = std::strtod(argv[i], &end);
        if (end == argv[i] || *end != '\0' || !(limit_s > 0)) return usage("bad --timeout");
      } else {
        const unsigned long long v = std::strtoull(argv[i], &end, 10);
        if (end == argv[i] || *end != '\0') return usage(("bad " + arg).c_str());
        (arg == "--mutants" ? mutants : arg == "--seed" ? seed : from) = v;
      }
      continue;
    }
    std::error_code ec;
    if (fs::is_directory(arg, ec)) {
      std::vector<fs::path> files;
      for (const auto& entry : fs::directory_iterator(arg, ec))
        if (entry.is_regular_file()) files.push_back(entry.path());
      if (ec) return usage(("cannot list " + arg + ": " + ec.message()).c_str());
      std::sort(files.begin(), files.end());
      inputs.insert(inputs.end(), files.begin(), files.end());
    } else if (fs::is_regular_file(arg, ec)) {
      inputs.emplace_back(arg);
    } else {
      return usage(("no such file or folder: " + arg).c_str());
    }
  }
  if (inputs.empty()) return usage("no input to replay");

  std::vector<std::vector<char>> seeds;
  for (const auto& path : inputs) {
    std::ifstream in(path, std::ios::binary);
    seeds.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    if (!in.good() && !in.eof()) {
      std::fprintf(stderr, "replay: cannot read %s\n", path.c_str());
      return 2;
    }
  }

  const std::string harness = fs::path(argv[0]).filename().string();
  std::error_code cwd_error;
  const std::string here = fs::current_path(cwd_error).string() + "/";
  // Under a sanitizer its own report comes first, then the callback; its SEGV handler stays.
  std::signal(SIGABRT, on_signal);
  if (__sanitizer_set_death_callback != nullptr) {
    __sanitizer_set_death_callback(save_input);
  } else {
    for (int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL}) std::signal(sig, on_signal);
  }

  int slow = 0;
  double slowest_s = 0;
  std::string slowest;
  auto run_one = [&](const std::vector<char>& bytes, const std::string& name) {
    g_input = &bytes;
    const auto start = std::chrono::steady_clock::now();
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    g_input = nullptr;
    if (s > slowest_s) {
      slowest_s = s;
      slowest = name;
    }
    if (s > limit_s) {
      // Saved beside the crash files' names, with "slow" for "crash", to rerun alone.
      std::string saved = g_crash_path;
      if (const auto at = saved.rfind("replay-crash-"); at != std::string::npos) {
        saved.replace(at, 13, "replay-slow-");
      }
      std::ofstream(saved, std::ios::binary).write(bytes.data(),
                                                   static_cast<std::streamsize>(bytes.size()));
      std::fprintf(stderr, "replay: %s took %.2f s, over the %.2f s limit (saved as %s)\n",
                   name.c_str(), s, limit_s, saved.c_str());
      ++slow;
    }
  };
  for (std::size_t i = 0; i < seeds.size() && from == 0; ++i) {
    std::snprintf(g_crash_path, sizeof g_crash_path, "%sreplay-crash-%s-%s", here.c_str(),
                  harness.c_str(), inputs[i].filename().c_str());
    run_one(seeds[i], inputs[i].filename().string());
  }
  // Mutant k: seed k mod (number of seeds), edited 1 to 4 times; the generator's state depends
  // only on --seed and k's predecessors, so `--mutants N --seed S` makes the same N inputs.
  std::mt19937_64 rng(seed);
  for (unsigned long long k = 0; k < mutants; ++k) {
    std::vector<char> bytes = seeds[k % seeds.size()];
    for (unsigned edits = 1 + static_cast<unsigned>(rng() % 4); edits > 0; --edits) {
      mutate(bytes, rng);
    }
    if (k < from) continue;
    std::snprintf(g_crash_path, sizeof g_crash_path, "%sreplay-crash-%s-seed%llu-mutant%llu",
                  here.c_str(), harness.c_str(), seed, k);
    run_one(bytes, "mutant " + std::to_string(k) + " of " +
                       inputs[k % seeds.size()].filename().string());
  }
  std::printf("replay: %zu inputs and %llu mutants (seed %llu), slowest %.3f s (%s)\n",
              inputs.size(), mutants, seed, slowest_s, slowest.c_str());
  return slow == 0 ? 0 : 1;
}
