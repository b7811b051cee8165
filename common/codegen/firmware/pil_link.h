/* What the PIL image's start-up and its main loop share. */
#ifndef BUCKRL_PIL_LINK_H
#define BUCKRL_PIL_LINK_H

#include <stdint.h>

/* The word the stack is painted with before main. */
#define pil_paint 0xC5AC5AC5u

/* Ends the emulation with `code` (semihosting SYS_EXIT_EXTENDED). */
void pil_exit(uint32_t code);
/* Tells the host the MCU faulted at `pc` with the fault status registers, then exits. */
void pil_fault(uint32_t pc, uint32_t cfsr, uint32_t hfsr);
/* The painted stack's lowest and one-past-highest addresses. */
uint32_t pil_stack_bottom(void);
uint32_t pil_stack_top(void);

#endif
