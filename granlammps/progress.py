"""Progress bars of long runs: steps, simulated time and ETA (tqdm), shared by the engines."""
from __future__ import annotations


def sim_time_bar(steps: int, dt: float, desc: str, progress):
    """A tqdm bar over ``steps`` steps of ``dt`` [s] that shows, besides steps and ETA, the simulated time
    reached ("t = 1.25 ms of 2.5 ms"); ``progress`` None: shown on a terminal only, True: always."""
    from tqdm import tqdm

    def label(step):
        return f"t = {_si_time(step * dt)} of {_si_time(steps * dt)}"

    class SimTimeBar(tqdm):
        def update(self, n=1):
            self.set_postfix_str(label(min(self.n + n, steps)), refresh=False)
            return super().update(n)

    return SimTimeBar(total=steps, unit="step", unit_scale=True, desc=desc, disable=None if progress is None else False,
                      postfix=label(0),
                      bar_format="{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} steps{postfix} "
                                 "[{elapsed}<{remaining}, {rate_fmt}]")


def _si_time(t: float) -> str:
    """A time [s] with an SI prefix, 3 significant digits: "1.25 ms"."""
    for scale, unit in ((1.0, "s"), (1e-3, "ms"), (1e-6, "µs"), (1e-9, "ns")):
        if abs(t) >= scale:
            return f"{t / scale:.3g} {unit}"
    return f"{t / 1e-12:.3g} ps" if t else "0 s"
