/* The reset vector for golden.c on QEMU's MPS2 boards (AN386: Cortex-M4F).
 *
 * The ARMv7-M core takes its first stack pointer and its reset handler from
 * the table at address 0; newlib's semihosting start-up (rdimon-crt0,
 * `--specs=rdimon.specs`) then sets up the stack and heap, clears .bss, gets
 * argv from the QEMU command line and calls main. The FPU is switched on
 * first: golden.c is built for hard float, and an FP instruction with the
 * coprocessor off is a UsageFault. Linked with --section-start=.vectors=0.
 */
#include <stdint.h>

extern void _start(void);

static void reset(void) {
    volatile uint32_t *cpacr = (volatile uint32_t *)0xE000ED88u;
    *cpacr |= 0xFu << 20; /* CP10 and CP11: full access */
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    _start();
    for (;;) {
    }
}

/* A fault ends the run (QEMU exits with the semihosting status). */
static void fault(void) {
    __asm__ volatile("mov r0, #0x18\n\t" /* SYS_EXIT */
                     "ldr r1, =0x20023\n\t" /* ADP_Stopped_RunTimeErrorUnknown */
                     "bkpt 0xab" ::: "r0", "r1");
    for (;;) {
    }
}

/* Not static: the link keeps it by name (-u vectors), --gc-sections would drop it. */
void (*const vectors[16])(void);
__attribute__((section(".vectors"), used)) void (*const vectors[16])(void) = {
    (void (*)(void))0x20400000u, /* initial stack: the top of SSRAM2/3 */
    reset, fault, fault, fault, fault, fault, 0, 0, 0, 0, fault, fault, 0, fault, fault,
};
