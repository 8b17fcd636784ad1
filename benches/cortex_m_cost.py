#!/usr/bin/env python3
"""Exact instruction counts of the controller step on Cortex-M, by emulation.

    python3 benches/cortex_m_cost.py ELF TRIPLE [TRIPLE_OF_CPU]

ELF is the C ABI (``libstribeck_ffi.a`` for TRIPLE) linked statically by
``benches/cortex-m.sh``. The unicorn emulator (PyPI ``unicorn``; QEMU's CPU
models) loads it, builds each workload's config with ``stribeck_config_*_init``
(not counted) and then counts every instruction executed between the entry of
``stribeck_step_f32`` / ``stribeck_step_q24`` and its return, over the
benches' 1024-input sine sequence (``benches/benches/common/mod.rs``:
speed and reference 10 rad/s sines 8 samples apart). The count per step is
the exact total over the sequence divided by its length. It includes what a
C caller pays beyond ``ControllerConfig::step``: the call, the config's ready
check and the copy of the output.

Prints one line per workload and precision (``WORKLOADS="a b"`` in the
environment picks some of them):

    RESULT target=<triple> precision=<f32|q> workload=<name> instructions_per_step=<n>
"""

from __future__ import annotations

import math
import os
import struct
import sys
from typing import Dict, List, Tuple

from unicorn import UC_ARCH_ARM, UC_HOOK_CODE, UC_MODE_MCLASS, UC_MODE_THUMB, Uc
from unicorn import arm_const as arm

# benches/benches/common/mod.rs and stribeck_core::presets (Table I)
INERTIA = 9.1e-5
TORQUE_CONSTANT = 0.134
COULOMB = 0.0043119
VISCOUS = 2.1e-6 / (2 * math.pi / 60.0)
CUTOFF = 200.0
ZERO_SPEED_BAND = 0.1
TS = 1e-4
CURRENT_LIMIT = 3.0
MAX_SPEED = 3000.0 * 2 * math.pi / 60.0
MAX_ANGLE = 100.0 * 2 * math.pi
BLOCK = 1024

MODES = {"torque": 0, "velocity": 1, "position": 2}
COMPENSATIONS = {"none": 0, "model": 1, "dob": 2, "dob_rtob": 3, "lugre": 4}
LOW_SPEED = {"ramp": 0, "reference": 1, "demand": 2}

CPUS = {
    "thumbv7em-none-eabihf": arm.UC_CPU_ARM_CORTEX_M4,
    "thumbv7m-none-eabi": arm.UC_CPU_ARM_CORTEX_M3,
    "thumbv6m-none-eabi": arm.UC_CPU_ARM_CORTEX_M0,
}


def workloads() -> Dict[str, dict]:
    """The callgrind workloads (benches/examples/step_cost.rs), as C parameters."""
    kp = INERTIA * 100.0 / TORQUE_CONSTANT
    base = dict(
        mode="velocity",
        compensation="dob_rtob",
        velocity_pid=(kp, kp * 20.0, 0.0, 0.0, 1.0),
        position_pid=(0.0, 0.0, 0.0, 0.0, math.inf),
        breakaway=COULOMB,
        low_speed="ramp",
        bristle=(0.0, 0.0),
        adaptation=(0.0, 0.0, 0.0),
    )
    low = dict(base, compensation="model", breakaway=0.0065, low_speed="demand")
    return {
        "velocity_pi_dob_rtob": base,
        "full_pid": dict(base, velocity_pid=(kp, kp * 20.0, kp * 1e-3, 5e-4, 1.0)),
        "torque_dob_rtob": dict(base, mode="torque"),
        "low_speed_demand": low,
        "low_speed_lugre": dict(low, compensation="lugre", bristle=(65.0, 0.077)),
        "low_speed_adaptation": dict(low, adaptation=(0.5, 0.1, 10.0)),
    }


def pack_params(w: dict) -> bytes:
    """``StribeckParams`` as repr(C) lays it out on AAPCS (doubles 8-aligned)."""
    friction = (COULOMB, w["breakaway"], VISCOUS, COULOMB, w["breakaway"], VISCOUS, 1.0, 2.0)
    return struct.pack(
        "<dII5d5ddddd I4x 8d d B7x dddd I4x d dd ddd",
        TS,
        MODES[w["mode"]],
        COMPENSATIONS[w["compensation"]],
        *w["velocity_pid"],
        *w["position_pid"],
        INERTIA,
        TORQUE_CONSTANT,
        CUTOFF,
        0.0,  # reaction cutoff 0: None, the DOB's filter (Table I's)
        0,  # zoh
        *friction,
        ZERO_SPEED_BAND,
        0,
        CURRENT_LIMIT,
        math.inf,
        MAX_SPEED,
        MAX_ANGLE,
        LOW_SPEED[w["low_speed"]],
        0.0,  # demand band: the default
        *w["bristle"],
        *w["adaptation"],
    )


PARAMS_SIZE = 304  # sizeof(StribeckParams), checked by cortex-m.sh against the header


def inputs() -> List[Tuple[float, float]]:
    """(omega, omega_ref) of common::velocity_inputs, rad/s."""
    w = 2 * math.pi / BLOCK
    return [(10.0 * math.sin(w * (k - 8.0)), 10.0 * math.sin(w * k)) for k in range(BLOCK)]


def symbols(elf: bytes) -> Dict[str, int]:
    """Function symbols of an ELF32 little-endian file."""
    shoff, = struct.unpack_from("<I", elf, 0x20)
    shentsize, shnum = struct.unpack_from("<HH", elf, 0x2E)
    sections = [struct.unpack_from("<IIIIIIIIII", elf, shoff + k * shentsize) for k in range(shnum)]
    out = {}
    for sh in sections:
        if sh[1] != 2:  # SHT_SYMTAB
            continue
        strtab = sections[sh[6]]
        for k in range(sh[5] // 16):
            name, value, _, info, _, _ = struct.unpack_from("<IIIBBH", elf, sh[4] + 16 * k)
            start = strtab[4] + name
            text = elf[start : elf.index(b"\0", start)].decode()
            if info & 0xF == 2:  # STT_FUNC
                out[text] = value & ~1
    return out


def load(uc: Uc, elf: bytes) -> None:
    """Maps and writes the PT_LOAD segments."""
    phoff, = struct.unpack_from("<I", elf, 0x1C)
    phentsize, phnum = struct.unpack_from("<HH", elf, 0x2A)
    for k in range(phnum):
        kind, offset, vaddr, _, filesz, memsz, _, _ = struct.unpack_from("<8I", elf, phoff + k * phentsize)
        if kind != 1 or memsz == 0:
            continue
        start = vaddr & ~0xFFF
        size = ((vaddr + memsz + 0xFFF) & ~0xFFF) - start
        uc.mem_map(start, size)
        uc.mem_write(vaddr, elf[offset : offset + filesz])


RAM, RAM_SIZE = 0x2000_0000, 0x10_0000
STACK_TOP = RAM + RAM_SIZE - 16
RETURN = 0x0FFF_FFF0  # a mapped address the calls return to
CONFIG, STATE, PARAMS, ERROR, INPUT, OUTPUT = (RAM + k * 0x4000 for k in range(6))


class Target:
    def __init__(self, elf_path: str, triple: str):
        elf = open(elf_path, "rb").read()
        self.sym = symbols(elf)
        self.uc = Uc(UC_ARCH_ARM, UC_MODE_THUMB | UC_MODE_MCLASS)
        self.uc.ctl_set_cpu_model(CPUS[triple])
        load(self.uc, elf)
        self.uc.mem_map(RAM, RAM_SIZE)
        self.uc.mem_map(RETURN & ~0xFFF, 0x1000)
        self.count = 0

    def call(self, name: str, *args: int, counted: bool = False) -> int:
        uc = self.uc
        for reg, value in zip((arm.UC_ARM_REG_R0, arm.UC_ARM_REG_R1, arm.UC_ARM_REG_R2, arm.UC_ARM_REG_R3), args):
            uc.reg_write(reg, value)
        uc.reg_write(arm.UC_ARM_REG_SP, STACK_TOP)
        uc.reg_write(arm.UC_ARM_REG_LR, RETURN | 1)
        hook = None
        if counted:
            def tick(_uc, _address, _size, _data):
                self.count += 1

            hook = uc.hook_add(UC_HOOK_CODE, tick)
            # unicorn instruments code for a hook when it translates it: the
            # blocks translated before the hook (the soft-float and 64-bit
            # multiply helpers that building the config ran) would not be
            # counted. (They were not, until this flush: M0 f32 with
            # adaptation counted 1629 instead of 4174 instructions a step.)
            uc.ctl_flush_tb()
        try:
            uc.emu_start(self.sym[name] | 1, RETURN)
        finally:
            if hook is not None:
                uc.hook_del(hook)
        return uc.reg_read(arm.UC_ARM_REG_R0)


def q24(x: float) -> int:
    v = round(x / MAX_SPEED * 2**24)
    return max(-(2**31), min(2**31 - 1, v))


def measure(t: Target, precision: str, params: bytes) -> float:
    uc = t.uc
    uc.mem_write(CONFIG, bytes(0x4000))
    uc.mem_write(STATE, bytes(0x4000))
    uc.mem_write(PARAMS, params)
    code = t.call(f"stribeck_config_{precision}_init", CONFIG, PARAMS, ERROR)
    if code != 0:
        err = uc.mem_read(ERROR, 16 + 64)
        name = bytes(err[16:]).split(b"\0")[0].decode()
        raise SystemExit(f"config refused ({precision}): code {code}, parameter {name}")
    t.count = 0
    for omega, omega_ref in inputs():
        if precision == "f32":
            uc.mem_write(INPUT, struct.pack("<4f", omega, 0.0, omega_ref, 0.0))
        else:
            uc.mem_write(INPUT, struct.pack("<4i", q24(omega), 0, q24(omega_ref), 0))
        t.call(f"stribeck_step_{precision}", CONFIG, STATE, INPUT, OUTPUT, counted=True)
    current = struct.unpack_from("<f" if precision == "f32" else "<i", uc.mem_read(OUTPUT, 4))[0]
    if not math.isfinite(current):
        raise SystemExit(f"{precision}: the last command is {current}")
    return t.count / BLOCK


def main() -> None:
    elf_path, triple = sys.argv[1], sys.argv[2]
    t = Target(elf_path, triple)
    # WORKLOADS="velocity_pi_dob_rtob full_pid" picks some (default: all).
    wanted = os.environ.get("WORKLOADS", "").split()
    for name, w in workloads().items():
        if wanted and name not in wanted:
            continue
        params = pack_params(w)
        assert len(params) == PARAMS_SIZE, len(params)
        for precision in ("f32", "q24"):
            n = measure(t, precision, params)
            label = "q" if precision == "q24" else "f32"
            print(f"RESULT target={triple} precision={label} workload={name} instructions_per_step={n:.1f}")


if __name__ == "__main__":
    main()
