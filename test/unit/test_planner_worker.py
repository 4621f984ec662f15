"""The planning job's progress record: every change of phase is kept in order (the
node's feedback shows each phase, however short), repeated reports of one phase are
not."""

from __future__ import annotations

from tmkit_planner.worker import Job

from tmkit.tmp.progress import Phase, Progress


def test_every_change_of_phase_is_kept_once_in_order() -> None:
    job = Job(problem=None, options=None)  # type: ignore[arg-type]  (not run here)
    phases = [Phase.TASK, Phase.TASK, Phase.MOTION, Phase.MOTION, Phase.TASK, Phase.VERIFY]
    for k, phase in enumerate(phases):
        job.report(Progress(phase, task_plans=k))
    assert [p.phase for p in job.phase_changes] == [
        Phase.TASK,
        Phase.MOTION,
        Phase.TASK,
        Phase.VERIFY,
    ]
    assert [p.task_plans for p in job.phase_changes] == [0, 2, 4, 5]
    assert job.progress is not None and job.progress.task_plans == 5
