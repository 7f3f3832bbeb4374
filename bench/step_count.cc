// Counts the instructions the CPU itself executes inside one function of a
// program, by single-stepping it under ptrace (Linux x86-64). It exists for
// the instruction sets valgrind cannot run (AVX-512: valgrind 3.19 stops at
// the first EVEX instruction) on machines without hardware counters (a
// virtual machine without `perf`): every step is one retired instruction, so
// the count is exact and does not depend on the machine's speed or load.
//
//   step_count OFFSET PROGRAM [ARGS...]
//
// OFFSET (hexadecimal) is the function's address in PROGRAM's file, as `nm`
// prints it; bench/count_instructions.sh finds it from a symbol name. Every
// call of the function is counted from its first instruction to its return
// (calls it makes included), on the thread that calls it; the total and the
// number of calls go to stderr. Slow: about 3-6 us per instruction.
#include <sys/personality.h>
#include <sys/ptrace.h>
#include <sys/user.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cinttypes>
#include <climits>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

namespace {

[[noreturn]] void Die(const std::string& what) {
  std::fprintf(stderr, "step_count: %s: %s\n", what.c_str(), std::strerror(errno));
  std::exit(2);
}

// Load address of the program's first mapping (file offset 0) in process pid.
std::uintptr_t LoadBase(pid_t pid, const std::string& program) {
  char real[PATH_MAX];
  if (realpath(program.c_str(), real) == nullptr) Die("realpath " + program);
  std::ifstream maps("/proc/" + std::to_string(pid) + "/maps");
  std::string line;
  while (std::getline(maps, line)) {
    std::istringstream in(line);
    std::string range, perms, offset, dev, inode, path;
    in >> range >> perms >> offset >> dev >> inode >> path;
    if (path == real && std::stoull(offset, nullptr, 16) == 0) return std::stoull(range, nullptr, 16);
  }
  errno = ENOENT;
  Die("no mapping of " + std::string(real));
}

void Wait(pid_t pid, int* status) {
  if (waitpid(pid, status, 0) < 0) Die("waitpid");
}

// Writes `byte` at addr, returning the word that was there.
long Patch(pid_t pid, std::uintptr_t addr, unsigned char byte) {
  errno = 0;
  const long word = ptrace(PTRACE_PEEKTEXT, pid, addr, nullptr);
  if (errno != 0) Die("peek");
  const long patched = static_cast<long>((static_cast<unsigned long>(word) & ~0xffUL) | byte);
  if (ptrace(PTRACE_POKETEXT, pid, addr, patched) < 0) Die("poke");
  return word;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: step_count OFFSET_HEX PROGRAM [ARGS...]\n");
    return 2;
  }
  const std::uintptr_t offset = std::stoull(argv[1], nullptr, 16);
  const pid_t pid = fork();
  if (pid < 0) Die("fork");
  if (pid == 0) {
    personality(ADDR_NO_RANDOMIZE);
    if (ptrace(PTRACE_TRACEME, 0, nullptr, nullptr) < 0) Die("traceme");
    execv(argv[2], argv + 2);
    Die("exec " + std::string(argv[2]));
  }
  int status = 0;
  Wait(pid, &status);  // stopped at the exec
  if (!WIFSTOPPED(status)) Die("child did not stop at exec");
  ptrace(PTRACE_SETOPTIONS, pid, nullptr, PTRACE_O_EXITKILL);
  const std::uintptr_t entry = LoadBase(pid, argv[2]) + offset;
  const long original = Patch(pid, entry, 0xcc);  // int3 at the function's entry
  std::uint64_t total = 0, calls = 0;
  long pending_signal = 0;  // a signal the program received while stopped, delivered on resuming it
  for (;;) {
    if (ptrace(PTRACE_CONT, pid, nullptr, reinterpret_cast<void*>(pending_signal)) < 0) Die("cont");
    pending_signal = 0;
    Wait(pid, &status);
    if (WIFEXITED(status) || WIFSIGNALED(status)) break;
    const int sig = WSTOPSIG(status);
    user_regs_struct regs{};
    if (ptrace(PTRACE_GETREGS, pid, nullptr, &regs) < 0) Die("getregs");
    if (sig != SIGTRAP || regs.rip != entry + 1) {  // another signal: pass it on
      pending_signal = sig;
      continue;
    }
    // At the breakpoint: put the instruction back, step from the entry to the return.
    if (ptrace(PTRACE_POKETEXT, pid, entry, original) < 0) Die("poke");
    regs.rip = entry;
    if (ptrace(PTRACE_SETREGS, pid, nullptr, &regs) < 0) Die("setregs");
    errno = 0;
    const auto return_address = static_cast<std::uintptr_t>(ptrace(PTRACE_PEEKDATA, pid, regs.rsp, nullptr));
    if (errno != 0) Die("peek return address");
    const std::uintptr_t entry_rsp = regs.rsp;
    std::uint64_t n = 0;
    for (;;) {
      if (ptrace(PTRACE_SINGLESTEP, pid, nullptr, reinterpret_cast<void*>(pending_signal)) < 0) Die("step");
      pending_signal = 0;
      Wait(pid, &status);
      if (WIFEXITED(status) || WIFSIGNALED(status)) Die("the program ended inside the function");
      // A signal stop is not a retired instruction: deliver the signal with the next step.
      if (WSTOPSIG(status) != SIGTRAP) {
        pending_signal = WSTOPSIG(status);
        continue;
      }
      ++n;
      if (ptrace(PTRACE_GETREGS, pid, nullptr, &regs) < 0) Die("getregs");
      if (regs.rip == return_address && regs.rsp > entry_rsp) break;
    }
    total += n;
    ++calls;
    Patch(pid, entry, 0xcc);  // re-arm for the next call
  }
  std::fprintf(stderr, "step_count: %" PRIu64 " instructions in %" PRIu64 " call(s)\n", total, calls);
  return 0;
}
