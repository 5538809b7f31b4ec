/*
 * Start-up for the C test programs on QEMU's mps2-an386 (Cortex-M4F): vector table, FPU on,
 * .data copied from flash, .bss zeroed, the stack painted (its high-water mark is reported at
 * exit), SysTick as an instruction counter (under -icount shift=0 a guest instruction is 1 ns
 * and SysTick, on the 25 MHz core clock, counts one per 40 instructions), semihosting output
 * and exit (QEMU exits 0 on success, 1 on failure).
 */
#include <stdint.h>

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _stack_bottom, _stack_top;
int main(void);

#ifdef CROPDUST_NEWLIB
/* newlib's semihosting (librdimon): open the console; its _sbrk honours __heap_limit. */
void initialise_monitor_handles(void);
int fflush(void *);
extern uint32_t __heap_limit;
#endif

#define STACK_PAINT 0xCCCCCCCCu
#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define SYST_PERIOD 0x01000000u
#define INSTRUCTIONS_PER_COUNT 40u

static volatile uint32_t systick_wraps;

/* Semihosting call `op` with argument block `arg`. */
static int semihost(int op, void *arg) {
    register int r0 __asm__("r0") = op;
    register void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

static void sh_write0(const char *s) { semihost(0x04, (void *)s); }

static void __attribute__((noreturn)) sh_exit(int ok) {
    /* SYS_EXIT: ADP_Stopped_ApplicationExit (QEMU exits 0) or ADP_Stopped_RunTimeErrorUnknown. */
    semihost(0x18, (void *)(uintptr_t)(ok ? 0x20026u : 0x20023u));
    for (;;) {
    }
}

static void sh_decimal(uint32_t v) {
    char buf[11];
    int i = 10;
    buf[10] = 0;
    do {
        buf[--i] = (char)('0' + v % 10u);
        v /= 10u;
    } while (v != 0u && i > 0);
    sh_write0(buf + i);
}

/* Guest instructions since reset (SysTick counts times 40; resolution 40). */
uint64_t drive_instructions(void) {
    uint32_t w, v;
    do {
        w = systick_wraps;
        v = SYST_CVR;
    } while (w != systick_wraps);
    return ((uint64_t)w * SYST_PERIOD + (SYST_PERIOD - 1u - v)) * INSTRUCTIONS_PER_COUNT;
}

void SysTick_Handler(void) { systick_wraps++; }

void HardFault_Handler(void) {
    sh_write0("m4f: HardFault\n");
    sh_exit(0);
}

void Default_Handler(void) {
    sh_write0("m4f: unexpected exception\n");
    sh_exit(0);
}

/* Plain loops, not memcpy or memset calls: nothing is set up yet. */
__attribute__((optimize("no-tree-loop-distribute-patterns"))) void reset_c(void) {
    uint32_t *src = &_sidata;
    uint32_t *dst;
    uint32_t *sp;
    uint32_t *p;
    int rc;
    for (dst = &_sdata; dst < &_edata;) {
        *dst++ = *src++;
    }
    for (dst = &_sbss; dst < &_ebss;) {
        *dst++ = 0u;
    }
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    for (p = &_stack_bottom; p < sp - 64; p++) {
        *p = STACK_PAINT;
    }
    SYST_RVR = SYST_PERIOD - 1u;
    SYST_CVR = 0u;
    SYST_CSR = 7u; /* core clock, interrupt, enable */
#ifdef CROPDUST_NEWLIB
    __heap_limit = (uint32_t)(uintptr_t)&_stack_bottom;
    initialise_monitor_handles();
#endif
    rc = main();
#ifdef CROPDUST_NEWLIB
    fflush(0);
#endif
    for (p = &_stack_bottom; p < &_stack_top && *p == STACK_PAINT; p++) {
    }
    sh_write0("m4f: stack_high_water=");
    sh_decimal((uint32_t)((uintptr_t)&_stack_top - (uintptr_t)p));
    sh_write0(" bytes of ");
    sh_decimal((uint32_t)((uintptr_t)&_stack_top - (uintptr_t)&_stack_bottom));
    sh_write0("\n");
    sh_exit(rc == 0);
}

/* The FPU (CP10, CP11) is enabled before any C code runs. */
__attribute__((naked)) void Reset_Handler(void) {
    __asm__ volatile("ldr r0, =0xE000ED88\n"
                     "ldr r1, [r0]\n"
                     "orr r1, r1, #0xF00000\n"
                     "str r1, [r0]\n"
                     "dsb\n"
                     "isb\n"
                     "b reset_c\n");
}

typedef void (*handler)(void);

__attribute__((section(".vectors"), used)) static const handler vectors[16] = {
    (handler)(uintptr_t)&_stack_top, /* initial stack pointer */
    Reset_Handler,
    Default_Handler,   /* NMI */
    HardFault_Handler, /* HardFault */
    Default_Handler,   /* MemManage */
    Default_Handler,   /* BusFault */
    Default_Handler,   /* UsageFault */
    0,
    0,
    0,
    0,
    Default_Handler, /* SVCall */
    Default_Handler, /* DebugMonitor */
    0,
    Default_Handler, /* PendSV */
    SysTick_Handler,
};
