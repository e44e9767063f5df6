# Entry point and marker functions of the freestanding rv32 benchmark programs.
# qemu-user starts a static ELF at _start with sp at argc, argv[] above it.
  .section .text.start, "ax"
  .globl _start
_start:
  .option push
  .option norelax
  la gp, __global_pointer$   # the linker relaxes data accesses against gp
  .option pop
  lw a0, 0(sp)               # argc
  addi a1, sp, 4             # argv
  call main
  .globl sg_rt_exit
sg_rt_exit:
  li a7, 93                  # Linux exit(a0): qemu-user ends the program here
  ecall
1:
  j 1b

# Markers: a single `ret` each, in assembly so they are never inlined and
# their addresses are fixed. The counter starts when a begin marker's `ret`
# runs (not counted) and stops when an end marker's `ret` is reached (not
# counted): what is counted is the caller's code between the two calls plus
# the call into the end marker.
  .text
  .globl sg_mark_begin_0, sg_mark_end_0, sg_mark_begin_1, sg_mark_end_1
sg_mark_begin_0:
  ret
sg_mark_end_0:
  ret
sg_mark_begin_1:
  ret
sg_mark_end_1:
  ret
