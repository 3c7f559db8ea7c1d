"""
Which stamps belong to the samples' timeline: a clock jump is taken only once confirmed.

A driver's stamps can jump: a clock stepped by NTP or PTP, a sim restarted under a running
controller, one glitched message.
Taking a lone stamp far ahead as the new time would refuse every later sample on the true
timeline as older, and lock the controller out until it is restarted. So a stamp more than
``max_stamp_lead`` ahead of the last sample computed, or as far behind it, starts a candidate
timeline, refused;
each later sample (a new stamp) within ``max_stamp_lead`` ahead of the candidate's newest
continues it, and after ``clock_jump_samples`` consecutive samples the jump is taken. A
sample back on the old timeline ends the candidate. Pure logic: the controller node feeds it
the stamps [ns] of its inputs.
"""

from __future__ import annotations

from .input_guard import RejectedInput

__all__ = ['StampTimeline']


class StampTimeline:
    """
    The confirmation of forward clock jumps; see the module docstring.

    Parameters
    ----------
    lead_ns : int
        ``max_stamp_lead`` [ns]: a stamp further ahead of the last sample is a jump.
    confirm : int
        ``clock_jump_samples``: consecutive samples that confirm a jump.

    """

    def __init__(self, lead_ns: int, confirm: int) -> None:
        self.lead_ns = lead_ns
        self.confirm = confirm
        self.candidate: tuple[int, int, int] | None = None  # (first, newest, samples)

    def check(self, stamp: int, last: int | None, lead_ns: int | None = None) -> int | None:
        """
        Place ``stamp`` against ``last``, the newest stamp computed on.

        ``lead_ns``: a tighter bound than ``max_stamp_lead`` for this stamp (the wall time
        since the last sample arrived, in real time).

        Returns None for a stamp on the current timeline, up to ``max_stamp_lead`` behind
        ``last`` (whether it is older than what its topic already gave is the caller's to
        check), or the first stamp of a jump, forward or backward, that
        ``stamp`` confirms (take the new timeline from there). Raises RejectedInput for a
        jumped stamp not yet confirmed.
        """
        if last is None:
            return None
        lead = self.lead_ns if lead_ns is None else min(self.lead_ns, lead_ns)
        if -self.lead_ns <= stamp - last <= lead:
            self.candidate = None  # back on the old timeline: a jump is not confirmed
            return None
        c = self.candidate
        if c is not None and 0 <= stamp - c[1] <= self.lead_ns:
            c = (c[0], stamp, c[2] + 1) if stamp > c[1] else c
        else:
            c = (stamp, stamp, 1)
        self.candidate = c
        if c[2] >= self.confirm:
            self.candidate = None
            return c[0]
        where = 'ahead of' if stamp > last else 'behind'
        raise RejectedInput(
            f'stamp {stamp * 1e-9:.6f} s is {abs(stamp - last) * 1e-9:.3f} s {where} the last '
            f'sample computed: a clock jump is taken once {self.confirm} consecutive samples '
            f'are on it ({c[2]} so far)')

    def clear(self) -> None:
        """Forget a candidate jump (new inputs, a new activation)."""
        self.candidate = None
