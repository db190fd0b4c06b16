#include "ipopt_clock.hpp"

#include <dlfcn.h>
#include <elf.h>
#include <link.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <IpIpoptApplication.hpp>
#include <cstdint>
#include <cstring>
#include <ctime>
#include <mutex>

namespace vgc::detail {
namespace {

/// What Ipopt reads as CPU time (`ru_utime`) and system time (`ru_stime`, zero).
int monotonicUsage(int /*who*/, struct rusage* usage) {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  std::memset(usage, 0, sizeof(*usage));
  usage->ru_utime.tv_sec = now.tv_sec;
  usage->ru_utime.tv_usec = now.tv_nsec / 1000;
  return 0;
}

#if defined(__x86_64__)
constexpr std::uint32_t kJumpSlot = R_X86_64_JUMP_SLOT;
constexpr std::uint32_t kGlobalData = R_X86_64_GLOB_DAT;
#elif defined(__aarch64__)
constexpr std::uint32_t kJumpSlot = R_AARCH64_JUMP_SLOT;
constexpr std::uint32_t kGlobalData = R_AARCH64_GLOB_DAT;
#endif

struct Search {
  const char* library = nullptr;  ///< The path of the object that defines Ipopt's entry point.
  bool patched = false;
};

/// Overwrites the object's relocated pointers to `getrusage` (its PLT and GOT slots).
int patchObject(dl_phdr_info* info, std::size_t, void* data) {
  auto& search = *static_cast<Search*>(data);
  if (info->dlpi_name == nullptr || std::strcmp(info->dlpi_name, search.library) != 0) return 0;
#if defined(__x86_64__) || defined(__aarch64__)
  const ElfW(Dyn)* dynamic = nullptr;
  ElfW(Addr) relro_begin = 0, relro_end = 0;
  for (int h = 0; h < info->dlpi_phnum; ++h) {
    const ElfW(Phdr) & header = info->dlpi_phdr[h];
    if (header.p_type == PT_DYNAMIC) dynamic = reinterpret_cast<const ElfW(Dyn)*>(info->dlpi_addr + header.p_vaddr);
    if (header.p_type == PT_GNU_RELRO) {
      relro_begin = info->dlpi_addr + header.p_vaddr;
      relro_end = relro_begin + header.p_memsz;
    }
  }
  if (dynamic == nullptr) return 1;
  // glibc relocates these addresses in place on these platforms; an unrelocated one is an offset.
  auto address = [&](ElfW(Addr) value) { return value < info->dlpi_addr ? info->dlpi_addr + value : value; };
  const ElfW(Sym)* symbols = nullptr;
  const char* names = nullptr;
  const ElfW(Rela) * tables[2] = {nullptr, nullptr};
  std::size_t sizes[2] = {0, 0};
  for (const ElfW(Dyn)* entry = dynamic; entry->d_tag != DT_NULL; ++entry) {
    switch (entry->d_tag) {
      case DT_SYMTAB:
        symbols = reinterpret_cast<const ElfW(Sym)*>(address(entry->d_un.d_ptr));
        break;
      case DT_STRTAB:
        names = reinterpret_cast<const char*>(address(entry->d_un.d_ptr));
        break;
      case DT_JMPREL:
        tables[0] = reinterpret_cast<const ElfW(Rela)*>(address(entry->d_un.d_ptr));
        break;
      case DT_PLTRELSZ:
        sizes[0] = entry->d_un.d_val;
        break;
      case DT_RELA:
        tables[1] = reinterpret_cast<const ElfW(Rela)*>(address(entry->d_un.d_ptr));
        break;
      case DT_RELASZ:
        sizes[1] = entry->d_un.d_val;
        break;
      default:
        break;
    }
  }
  if (symbols == nullptr || names == nullptr) return 1;
  const long page = sysconf(_SC_PAGESIZE);
  for (int t = 0; t < 2; ++t) {
    for (std::size_t r = 0; tables[t] != nullptr && r < sizes[t] / sizeof(ElfW(Rela)); ++r) {
      const ElfW(Rela) & relocation = tables[t][r];
      const auto type = static_cast<std::uint32_t>(ELF64_R_TYPE(relocation.r_info));
      if (type != kJumpSlot && type != kGlobalData) continue;
      if (std::strcmp(names + symbols[ELF64_R_SYM(relocation.r_info)].st_name, "getrusage") != 0) continue;
      const ElfW(Addr) slot = info->dlpi_addr + relocation.r_offset;
      const bool read_only = slot >= relro_begin && slot < relro_end;
      void* start = reinterpret_cast<void*>(slot & ~static_cast<ElfW(Addr)>(page - 1));
      if (read_only && mprotect(start, static_cast<std::size_t>(page), PROT_READ | PROT_WRITE) != 0) continue;
      *reinterpret_cast<void**>(slot) = reinterpret_cast<void*>(&monotonicUsage);
      if (read_only) mprotect(start, static_cast<std::size_t>(page), PROT_READ);
      search.patched = true;
    }
  }
#endif
  return 1;
}

}  // namespace

bool useWallClockForIpopt() {
  static std::once_flag once;
  static bool patched = false;
  std::call_once(once, [] {
    Dl_info library{};
    if (dladdr(reinterpret_cast<void*>(&IpoptApplicationFactory), &library) == 0 || library.dli_fname == nullptr)
      return;
    Search search;
    search.library = library.dli_fname;
    dl_iterate_phdr(patchObject, &search);
    patched = search.patched;
  });
  return patched;
}

}  // namespace vgc::detail
