/* A QEMU TCG plugin that counts the guest instructions executed between two markers, for
 * fotsm's processor-in-the-loop runs (fotsm pil): the window opens when the instruction at
 * address `begin` executes and closes at `end`; each window's count is appended to the file
 * `out` as a little-endian uint64. Every instruction adds 1 to the counter inline, so the counts
 * are exact (QEMU counts instructions, not cycles: it models no pipeline, cache or wait state).
 *
 *   qemu-system-arm ... -plugin libinsn_count.so,begin=0x1f0,end=0x1f8,out=counts.bin
 *
 * Debian ships no plugin header (qemu-plugin.h), so the part of QEMU 7.2's plugin API used here
 * (API version 1) is declared below; the symbols are resolved in the QEMU binary at load. */
#include <inttypes.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define QEMU_PLUGIN_EXPORT __attribute__((visibility("default")))

typedef uint64_t qemu_plugin_id_t;

typedef struct {
    const char *target_name;
    struct {
        int min;
        int cur;
    } version;
    bool system_emulation;
    union {
        struct {
            int smp_vcpus;
            int max_vcpus;
        } system;
    };
} qemu_info_t;

struct qemu_plugin_tb;
struct qemu_plugin_insn;

enum qemu_plugin_cb_flags { QEMU_PLUGIN_CB_NO_REGS, QEMU_PLUGIN_CB_R_REGS, QEMU_PLUGIN_CB_RW_REGS };
enum qemu_plugin_op { QEMU_PLUGIN_INLINE_ADD_U64 };

typedef void (*qemu_plugin_vcpu_tb_trans_cb_t)(qemu_plugin_id_t id, struct qemu_plugin_tb *tb);
typedef void (*qemu_plugin_vcpu_udata_cb_t)(unsigned int vcpu_index, void *userdata);
typedef void (*qemu_plugin_udata_cb_t)(qemu_plugin_id_t id, void *userdata);

void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t id, qemu_plugin_vcpu_tb_trans_cb_t cb);
void qemu_plugin_register_vcpu_insn_exec_cb(struct qemu_plugin_insn *insn, qemu_plugin_vcpu_udata_cb_t cb,
                                            enum qemu_plugin_cb_flags flags, void *userdata);
void qemu_plugin_register_vcpu_insn_exec_inline(struct qemu_plugin_insn *insn, enum qemu_plugin_op op, void *ptr,
                                                uint64_t imm);
size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb *tb);
struct qemu_plugin_insn *qemu_plugin_tb_get_insn(const struct qemu_plugin_tb *tb, size_t idx);
uint64_t qemu_plugin_insn_vaddr(const struct qemu_plugin_insn *insn);
void qemu_plugin_register_atexit_cb(qemu_plugin_id_t id, qemu_plugin_udata_cb_t cb, void *userdata);
void qemu_plugin_outs(const char *string);

QEMU_PLUGIN_EXPORT int qemu_plugin_version = 1;

static uint64_t executed;     /* instructions executed since the start */
static uint64_t opened_at;    /* `executed` when the window opened */
static bool is_open;
static uint64_t begin_address, end_address;
static FILE *counts;

static void window_opens(unsigned int vcpu, void *data)
{
    (void)vcpu;
    (void)data;
    opened_at = executed;
    is_open = true;
}

static void window_closes(unsigned int vcpu, void *data)
{
    uint64_t inside = executed - opened_at;
    (void)vcpu;
    (void)data;
    if (is_open && counts != NULL) {
        fwrite(&inside, sizeof inside, 1, counts);
    }
    is_open = false;
}

static void translated(qemu_plugin_id_t id, struct qemu_plugin_tb *tb)
{
    size_t i;
    size_t n = qemu_plugin_tb_n_insns(tb);
    (void)id;
    for (i = 0; i < n; ++i) {
        struct qemu_plugin_insn *insn = qemu_plugin_tb_get_insn(tb, i);
        uint64_t address = qemu_plugin_insn_vaddr(insn);
        qemu_plugin_register_vcpu_insn_exec_inline(insn, QEMU_PLUGIN_INLINE_ADD_U64, &executed, 1);
        if (address == begin_address) {
            qemu_plugin_register_vcpu_insn_exec_cb(insn, window_opens, QEMU_PLUGIN_CB_NO_REGS, NULL);
        }
        if (address == end_address) {
            qemu_plugin_register_vcpu_insn_exec_cb(insn, window_closes, QEMU_PLUGIN_CB_NO_REGS, NULL);
        }
    }
}

static void finished(qemu_plugin_id_t id, void *data)
{
    (void)id;
    (void)data;
    if (counts != NULL) {
        fclose(counts);
        counts = NULL;
    }
}

/* The thumb bit (bit 0) of a function's symbol is not part of its first instruction's address. */
static uint64_t address_argument(const char *text)
{
    return strtoull(text, NULL, 0) & ~(uint64_t)1;
}

QEMU_PLUGIN_EXPORT int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t *info, int argc, char **argv)
{
    const char *path = NULL;
    int i;
    (void)info;
    for (i = 0; i < argc; ++i) {
        if (strncmp(argv[i], "begin=", 6) == 0) {
            begin_address = address_argument(argv[i] + 6);
        } else if (strncmp(argv[i], "end=", 4) == 0) {
            end_address = address_argument(argv[i] + 4);
        } else if (strncmp(argv[i], "out=", 4) == 0) {
            path = argv[i] + 4;
        }
    }
    if (path == NULL || begin_address == 0 || end_address == 0) {
        qemu_plugin_outs("insn_count: needs begin=ADDRESS,end=ADDRESS,out=FILE\n");
        return 1;
    }
    counts = fopen(path, "wb");
    if (counts == NULL) {
        qemu_plugin_outs("insn_count: cannot write the counts file\n");
        return 1;
    }
    qemu_plugin_register_vcpu_tb_trans_cb(id, translated);
    qemu_plugin_register_atexit_cb(id, finished, NULL);
    return 0;
}
