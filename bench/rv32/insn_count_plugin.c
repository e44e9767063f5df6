// A QEMU TCG plugin that counts executed guest instructions between marker
// functions, exactly, and how many of them ran inside soft-float routines.
//
// Why a plugin and not `-d exec` trace lines: the benchmark programs spend
// far more instructions setting up (uploading a table, arming modules) than
// in the ticks they measure, and a trace would have to print every one of
// them. Here every instruction only calls a tiny function; nothing is
// written until the program exits.
//
// Debian ships QEMU with plugin support but without its plugin header, so
// the few entry points used here are declared below from QEMU's documented
// plugin API (API version 1, QEMU 7.x). The loader checks the version.
//
// Arguments (-plugin FILE,config=PATH,out=PATH): the config file has lines
//   mark <begin_addr> <end_addr>     one pair of marker functions (hex)
//   softfloat <lo> <hi>              an address range [lo, hi) of soft-float code
//   exclude <lo> <hi>                a range never counted (the benchmark's fake hardware)
//   func <lo> <hi>                   a function, for the flat profile (index = order given)
// A segment starts when the first instruction of a begin marker runs and
// ends when the first instruction of its end marker runs; neither marker
// instruction is counted. Written to `out`, one line each:
//   seg <mark index> <instructions> <soft-float instructions>
//   func <mark index> <func index> <instructions, summed over that mark's segments>
#include <inttypes.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef uint64_t qemu_plugin_id_t;
struct qemu_plugin_tb;
struct qemu_plugin_insn;
struct qemu_info_t;
enum qemu_plugin_cb_flags { QEMU_PLUGIN_CB_NO_REGS = 0 };
typedef void (*tb_trans_cb)(qemu_plugin_id_t id, struct qemu_plugin_tb* tb);
typedef void (*insn_exec_cb)(unsigned int vcpu_index, void* userdata);
typedef void (*atexit_cb)(qemu_plugin_id_t id, void* userdata);

void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t id, tb_trans_cb cb);
size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb* tb);
struct qemu_plugin_insn* qemu_plugin_tb_get_insn(const struct qemu_plugin_tb* tb, size_t idx);
uint64_t qemu_plugin_insn_vaddr(const struct qemu_plugin_insn* insn);
void qemu_plugin_register_vcpu_insn_exec_cb(struct qemu_plugin_insn* insn, insn_exec_cb cb,
                                            enum qemu_plugin_cb_flags flags, void* userdata);
void qemu_plugin_register_atexit_cb(qemu_plugin_id_t id, atexit_cb cb, void* userdata);

__attribute__((visibility("default"))) int qemu_plugin_version = 1;

enum { kPlain = 0, kSoftFloat = 1, kBegin = 2, kEnd = 3, kExcluded = 4 };
enum { kMaxMarks = 16, kMaxRanges = 128, kMaxSegments = 4096, kMaxFuncs = 8192 };
// userdata: kind in bits 0-2, marker index in bits 3-6, function index + 1 above.
enum { kKindBits = 3, kMarkBits = 4 };

struct Range { uint64_t lo, hi; };
struct Segment { unsigned mark; uint64_t insns, soft; };

static uint64_t mark_begin[kMaxMarks], mark_end[kMaxMarks];
static unsigned n_marks;
static struct Range soft[kMaxRanges];
static unsigned n_soft;
static struct Range excluded[kMaxRanges];
static unsigned n_excluded;
static struct Range funcs[kMaxFuncs];
static unsigned n_funcs;
static uint64_t func_insns[kMaxMarks][kMaxFuncs];
static struct Segment segments[kMaxSegments];
static unsigned n_segments;
static bool overflow;
static char out_path[4096];

// The state while the guest runs: inside a segment or not.
static bool counting;
static unsigned current_mark;
static uint64_t insns, soft_insns;

static void on_insn(unsigned int vcpu, void* userdata) {
  (void)vcpu;
  const uintptr_t u = (uintptr_t)userdata;
  const unsigned kind = (unsigned)(u & ((1u << kKindBits) - 1));
  const unsigned mark = (unsigned)((u >> kKindBits) & ((1u << kMarkBits) - 1));
  if (kind == kBegin) {
    counting = true;
    current_mark = mark;
    insns = soft_insns = 0;
    return;
  }
  if (kind == kEnd) {
    if (counting && mark == current_mark) {
      if (n_segments < kMaxSegments) {
        segments[n_segments++] = (struct Segment){current_mark, insns, soft_insns};
      } else {
        overflow = true;
      }
    }
    counting = false;
    return;
  }
  if (counting && kind != kExcluded) {
    ++insns;
    if (kind == kSoftFloat) ++soft_insns;
    const uintptr_t f = u >> (kKindBits + kMarkBits);
    if (f != 0) ++func_insns[current_mark][f - 1];
  }
}

static bool in_ranges(const struct Range* r, unsigned n, uint64_t pc) {
  for (unsigned i = 0; i < n; ++i)
    if (pc >= r[i].lo && pc < r[i].hi) return true;
  return false;
}

// funcs are sorted by address and do not overlap (the driver makes sure).
static uintptr_t func_of(uint64_t pc) {
  unsigned lo = 0, hi = n_funcs;
  while (lo < hi) {
    const unsigned mid = (lo + hi) / 2;
    if (pc < funcs[mid].lo) {
      hi = mid;
    } else if (pc >= funcs[mid].hi) {
      lo = mid + 1;
    } else {
      return (uintptr_t)mid + 1;
    }
  }
  return 0;
}

static uintptr_t classify(uint64_t pc) {
  for (unsigned i = 0; i < n_marks; ++i) {
    if (pc == mark_begin[i]) return ((uintptr_t)i << kKindBits) | kBegin;
    if (pc == mark_end[i]) return ((uintptr_t)i << kKindBits) | kEnd;
  }
  const uintptr_t f = func_of(pc) << (kKindBits + kMarkBits);
  if (in_ranges(excluded, n_excluded, pc)) return f | kExcluded;
  if (in_ranges(soft, n_soft, pc)) return f | kSoftFloat;
  return f | kPlain;
}

static void on_translate(qemu_plugin_id_t id, struct qemu_plugin_tb* tb) {
  (void)id;
  const size_t n = qemu_plugin_tb_n_insns(tb);
  for (size_t i = 0; i < n; ++i) {
    struct qemu_plugin_insn* insn = qemu_plugin_tb_get_insn(tb, i);
    const uintptr_t ud = classify(qemu_plugin_insn_vaddr(insn));
    qemu_plugin_register_vcpu_insn_exec_cb(insn, on_insn, QEMU_PLUGIN_CB_NO_REGS, (void*)ud);
  }
}

static void on_exit_write(qemu_plugin_id_t id, void* userdata) {
  (void)id;
  (void)userdata;
  FILE* f = fopen(out_path, "w");
  if (f == NULL) {
    fprintf(stderr, "insn_count_plugin: cannot write %s\n", out_path);
    return;
  }
  for (unsigned i = 0; i < n_segments; ++i)
    fprintf(f, "seg %u %" PRIu64 " %" PRIu64 "\n", segments[i].mark, segments[i].insns, segments[i].soft);
  for (unsigned m = 0; m < n_marks; ++m)
    for (unsigned i = 0; i < n_funcs; ++i)
      if (func_insns[m][i] != 0) fprintf(f, "func %u %u %" PRIu64 "\n", m, i, func_insns[m][i]);
  if (overflow) fprintf(f, "overflow\n");
  fclose(f);
}

static int read_config(const char* path) {
  FILE* f = fopen(path, "r");
  if (f == NULL) {
    fprintf(stderr, "insn_count_plugin: cannot read config %s\n", path);
    return -1;
  }
  char word[32];
  uint64_t a, b;
  int rc = 0;
  while (fscanf(f, "%31s %" SCNx64 " %" SCNx64, word, &a, &b) == 3) {
    if (strcmp(word, "mark") == 0 && n_marks < kMaxMarks) {
      mark_begin[n_marks] = a;
      mark_end[n_marks] = b;
      ++n_marks;
    } else if (strcmp(word, "softfloat") == 0 && n_soft < kMaxRanges) {
      soft[n_soft++] = (struct Range){a, b};
    } else if (strcmp(word, "exclude") == 0 && n_excluded < kMaxRanges) {
      excluded[n_excluded++] = (struct Range){a, b};
    } else if (strcmp(word, "func") == 0 && n_funcs < kMaxFuncs &&
               (n_funcs == 0 || a >= funcs[n_funcs - 1].hi) && b > a) {
      funcs[n_funcs++] = (struct Range){a, b};
    } else {
      fprintf(stderr, "insn_count_plugin: bad or too many config lines (%s)\n", word);
      rc = -1;
    }
  }
  fclose(f);
  return rc;
}

__attribute__((visibility("default"))) int qemu_plugin_install(qemu_plugin_id_t id, const struct qemu_info_t* info,
                                                               int argc, char** argv) {
  (void)info;
  const char* config = NULL;
  for (int i = 0; i < argc; ++i) {
    if (strncmp(argv[i], "config=", 7) == 0) config = argv[i] + 7;
    if (strncmp(argv[i], "out=", 4) == 0) snprintf(out_path, sizeof out_path, "%s", argv[i] + 4);
  }
  if (config == NULL || out_path[0] == '\0') {
    fprintf(stderr, "insn_count_plugin: needs config=PATH and out=PATH\n");
    return -1;
  }
  if (read_config(config) != 0) return -1;
  qemu_plugin_register_vcpu_tb_trans_cb(id, on_translate);
  qemu_plugin_register_atexit_cb(id, on_exit_write, NULL);
  return 0;
}
