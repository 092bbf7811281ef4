/* Reset for the C golden test on QEMU mps2-an386: FPU on, .data copied, .bss zeroed,
 * semihosting stdio set up (newlib rdimon), then exit(main()) over semihosting. */
#include <stdint.h>
#include <stdlib.h>

extern uint32_t __data_start__, __data_end__, __data_load__, __bss_start__, __bss_end__, __stack;
extern int main(void);
extern void initialise_monitor_handles(void);

void reset_handler(void) {
    /* CPACR: full access to CP10 and CP11 (the FPU) before any float instruction. */
    *(volatile uint32_t *)0xE000ED88u |= 0xFu << 20;
    __asm volatile("dsb\n\tisb" ::: "memory");
    for (uint32_t *s = &__data_load__, *d = &__data_start__; d < &__data_end__;) *d++ = *s++;
    for (uint32_t *d = &__bss_start__; d < &__bss_end__;) *d++ = 0;
    initialise_monitor_handles();
    exit(main());
}

/* Any fault or unexpected interrupt ends the run with a failure status. */
static void fault_handler(void) { exit(3); }

__attribute__((section(".vectors"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))&__stack, reset_handler, fault_handler, fault_handler, fault_handler,
    fault_handler, fault_handler, 0, 0, 0, 0, fault_handler, fault_handler, 0, fault_handler,
    fault_handler,
};

/* newlib's exit() runs __libc_fini_array, which calls _fini (from crti.o, not linked
 * with -nostartfiles); nothing to finalise here. */
void _init(void) {}
void _fini(void) {}
