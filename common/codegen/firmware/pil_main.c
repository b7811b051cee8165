/* The buckrl processor-in-the-loop main loop: the host (buckrl, the simulator's side) sends
 * each switching period's samples over semihosting, this image runs the exported
 * buckrl_step on them and answers with the duty, the action and the SysTick ticks the step
 * took. Under QEMU's -icount the SysTick runs on virtual time that advances a fixed amount
 * per instruction, so the ticks count instructions; the 'H' answer carries a calibration.
 *
 * Requests (little-endian):    Answers:
 *   'H'                          'h' u32 state size, u32 ticks of an empty window,
 *                                    u32 ticks of 1000 nops, char[4] variant
 *   'R'                          'r' (buckrl_init done)
 *   'S' f32 vo, f32 il, f32 vin  's' f32 duty, i32 action, u32 ticks of the step
 *   'M'                          'm' u32 stack bytes the step used, u32 stack bytes in all
 *   'Q'                          (the emulation ends with code 0)
 *   anything else                '?' and the byte
 * A fault answers 'F' u32 pc, u32 CFSR, u32 HFSR and ends the emulation with code 3. */
#include <stdint.h>

#include "buckrl_controller.h"
#include "pil_link.h"

#define SYST_CSR (*(volatile uint32_t*)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t*)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t*)0xE000E018u)
#define SYST_MASK 0xFFFFFFu

static int32_t semihost(int32_t op, void* arg) {
  register int32_t r0 __asm("r0") = op;
  register void* r1 __asm("r1") = arg;
  __asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

static int32_t host_in, host_out;

static void open_console(void) {
  uint32_t args[3] = {(uint32_t) ":tt", 0u, 3u}; /* mode 0: read */
  host_in = semihost(0x01, args);
  args[1] = 4u; /* mode 4: write */
  host_out = semihost(0x01, args);
}

static void receive(void* p, uint32_t n) {
  uint32_t args[3] = {(uint32_t)host_in, (uint32_t)p, n};
  while (args[2] > 0u) {
    const uint32_t left = (uint32_t)semihost(0x06, args); /* SYS_READ: bytes not read */
    if (left == args[2]) pil_exit(0);                     /* end of input: the host left */
    args[1] += args[2] - left;
    args[2] = left;
  }
}

static void send(const void* p, uint32_t n) {
  uint32_t args[3] = {(uint32_t)host_out, (uint32_t)p, n};
  semihost(0x05, args);
}

void pil_exit(uint32_t code) {
  uint32_t args[2] = {0x20026u, code}; /* ADP_Stopped_ApplicationExit */
  for (;;) semihost(0x20, args);
}

void pil_fault(uint32_t pc, uint32_t cfsr, uint32_t hfsr) {
  const uint32_t words[3] = {pc, cfsr, hfsr};
  send("F", 1u);
  send(words, sizeof words);
  pil_exit(3u);
}

static uint32_t ticks_since(uint32_t start) { return (start - SYST_CVR) & SYST_MASK; }

/* Not inlined: the 2000-byte NOP block would push the main loop's jump table out of range. */
__attribute__((noinline)) static void hello(void) {
  uint32_t words[3];
  uint32_t t0 = SYST_CVR;
  words[1] = ticks_since(t0);
  t0 = SYST_CVR;
  __asm volatile(".rept 1000\n\tnop\n\t.endr");
  words[2] = ticks_since(t0);
  words[0] = buckrl_state_size();
  send("h", 1u);
  send(words, sizeof words);
  char variant[4] = {0, 0, 0, 0};
  for (int i = 0; i < 3 && buckrl_variant()[i]; ++i) variant[i] = buckrl_variant()[i];
  send(variant, 4u);
}

static buckrl_state state;
static uint32_t sp_at_step;

static void step(void) {
  float in[3];
  receive(in, sizeof in);
  __asm volatile("mov %0, sp" : "=r"(sp_at_step));
  const uint32_t t0 = SYST_CVR;
  const float duty = buckrl_step(&state, in[0], in[1], in[2]);
  const uint32_t ticks = ticks_since(t0);
  const int32_t action = buckrl_action(&state);
  send("s", 1u);
  send(&duty, 4u);
  send(&action, 4u);
  send(&ticks, 4u);
}

static void stack_use(void) {
  const uint32_t* w = (const uint32_t*)pil_stack_bottom();
  while ((uint32_t)w < pil_stack_top() && *w == pil_paint) ++w;
  const uint32_t words[2] = {sp_at_step > (uint32_t)w ? sp_at_step - (uint32_t)w : 0u,
                             pil_stack_top() - (uint32_t)w};
  send("m", 1u);
  send(words, sizeof words);
}

int main(void) {
  open_console();
  SYST_RVR = SYST_MASK;
  SYST_CVR = 0u;
  SYST_CSR = 5u; /* enabled, processor clock, no interrupt */
  for (;;) {
    uint8_t c;
    receive(&c, 1u);
    switch (c) {
      case 'H':
        hello();
        break;
      case 'R':
        buckrl_init(&state);
        send("r", 1u);
        break;
      case 'S':
        step();
        break;
      case 'M':
        stack_use();
        break;
      case 'Q':
        pil_exit(0u);
        break;
      default:
        send("?", 1u);
        send(&c, 1u);
        break;
    }
  }
}
