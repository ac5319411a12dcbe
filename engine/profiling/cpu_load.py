"""How busy the machine was during a measurement: the share of the CPU other processes took.

On a CPU rasteriser (llvmpipe) every other busy process competes with the frames being timed,
so `kurv profile` reads the kernel's counters before and after its timed rounds (Linux /proc;
elsewhere there is nothing to read and the share is unknown):

* /proc/stat, first line ``cpu user nice system idle iowait irq softirq steal guest
  guest_nice``: clock ticks (USER_HZ) summed over all CPUs since boot. guest and guest_nice are
  already counted in user and nice, so the capacity is the sum of the first eight fields and the
  busy time that capacity less idle and iowait.
* /proc/self/stat, fields 14 and 15 (utime, stime): this process's ticks, all its threads
  included (llvmpipe's rasteriser threads run inside it). The second field, the command name
  in parentheses, may hold spaces, so fields are counted after its closing parenthesis.

Other processes' share = (busy - own) / capacity over the interval: 0.5 on a 2-core machine
means one core's worth of other work for the whole run.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

PROC_STAT = Path("/proc/stat")
PROC_SELF_STAT = Path("/proc/self/stat")


@dataclass(frozen=True)
class CpuTimes:
    """Cumulative CPU counters at one moment, in clock ticks.

    Attributes:
        capacity: every CPU's ticks, busy or idle.
        busy: the ticks some process (or the kernel) ran.
        own: the ticks this process ran (user + system, all threads).
    """

    capacity: int
    busy: int
    own: int


@dataclass(frozen=True)
class CpuShare:
    """Who used the CPU between two `CpuTimes`, as fractions of the machine's capacity."""

    own: float
    other: float

    def as_dict(self) -> dict[str, float]:
        """The JSON form."""
        return {"own_share": round(self.own, 4), "other_share": round(self.other, 4)}


def parse_proc_stat(text: str) -> tuple[int, int]:
    """(capacity, busy) ticks from the text of /proc/stat."""
    first = text.splitlines()[0].split()
    if first[0] != "cpu":
        raise ValueError("/proc/stat does not start with the 'cpu' line")
    ticks = [int(v) for v in first[1:9]]  # user nice system idle iowait irq softirq steal
    ticks += [0] * (8 - len(ticks))  # old kernels have fewer fields
    capacity = sum(ticks)
    return capacity, capacity - ticks[3] - ticks[4]


def parse_self_stat(text: str) -> int:
    """This process's user + system ticks from the text of /proc/self/stat."""
    after_name = text[text.rindex(")") + 1:].split()  # field 3 (state) is after_name[0]
    return int(after_name[14 - 3]) + int(after_name[15 - 3])


def cpu_times() -> CpuTimes | None:
    """The counters now, or None where /proc cannot be read (not Linux)."""
    try:
        capacity, busy = parse_proc_stat(PROC_STAT.read_text())
        own = parse_self_stat(PROC_SELF_STAT.read_text())
    except (OSError, ValueError, IndexError):
        return None
    return CpuTimes(capacity, busy, own)


def cpu_share(before: CpuTimes | None, after: CpuTimes | None) -> CpuShare | None:
    """The shares of this process and of all others between two readings (None if unknown or
    if no tick passed)."""
    if before is None or after is None:
        return None
    capacity = after.capacity - before.capacity
    if capacity <= 0:
        return None
    own = after.own - before.own
    other = (after.busy - before.busy) - own
    return CpuShare(min(max(own / capacity, 0.0), 1.0), min(max(other / capacity, 0.0), 1.0))
