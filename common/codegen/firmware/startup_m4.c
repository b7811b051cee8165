/* Start-up for the buckrl PIL image: vector table, reset (copy .data, clear .bss, enable the
 * FPU, paint the stack) and a fault handler that reports the faulting pc to the host. */
#include <stdint.h>

#include "pil_link.h"

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _sstack, _estack;
int main(void);

#define CPACR (*(volatile uint32_t*)0xE000ED88u)
#define CFSR (*(volatile uint32_t*)0xE000ED28u)
#define HFSR (*(volatile uint32_t*)0xE000ED2Cu)

/* Fills the stack below the caller's frame with pil_paint, so the lowest word that no longer
 * holds it marks the deepest the stack has been. */
static void paint_stack(void) {
  uint32_t sp;
  __asm volatile("mov %0, sp" : "=r"(sp));
  for (uint32_t* w = &_sstack; (uint32_t)w < sp - 64u; ++w) *w = pil_paint;
}

void reset_handler(void) {
  const uint32_t* src = &_sidata;
  for (uint32_t* dst = &_sdata; dst < &_edata;) *dst++ = *src++;
  for (uint32_t* dst = &_sbss; dst < &_ebss;) *dst++ = 0;
  CPACR |= 0xFu << 20; /* CP10 and CP11: full access to the FPU */
  __asm volatile("dsb\n\tisb");
  paint_stack();
  main();
  pil_exit(0);
}

/* Called with the exception frame: r0-r3, r12, lr, pc, xpsr. */
void fault_report(const uint32_t* frame) { pil_fault(frame[6], CFSR, HFSR); }

__attribute__((naked)) void fault_handler(void) {
  __asm volatile(
      "tst lr, #4\n\t"
      "ite eq\n\t"
      "mrseq r0, msp\n\t"
      "mrsne r0, psp\n\t"
      "b fault_report");
}

uint32_t pil_stack_bottom(void) { return (uint32_t)&_sstack; }
uint32_t pil_stack_top(void) { return (uint32_t)&_estack; }

typedef void (*pil_vector)(void);
__attribute__((section(".isr_vector"), used)) static const pil_vector vectors[16] = {
    (pil_vector)&_estack,
    reset_handler,
    fault_handler,
    fault_handler,
    fault_handler,
    fault_handler,
    fault_handler,
    0,
    0,
    0,
    0,
    fault_handler,
    fault_handler,
    0,
    fault_handler,
    fault_handler};
