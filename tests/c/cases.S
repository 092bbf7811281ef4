/* The flat case file (svin-ffi/examples/c_cases.rs) as read-only data: flash on the
 * Cortex-M4F, .rodata on the host. Build with -DSVIN_CASES_FILE='"path/cases.bin"'. */
    .section .rodata.svin_cases, "a"
    .balign 8
    .global svin_cases
svin_cases:
    .incbin SVIN_CASES_FILE
    .global svin_cases_end
svin_cases_end:
#if defined(__linux__)
    .section .note.GNU-stack, "", %progbits
#endif
