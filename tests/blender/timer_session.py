"""The frame of the windowed session scripts (job_session.py, modal_session.py,
live_session.py): a Blender timer steps the script's checks in a real window, and the session
ends by printing one tagged JSON line and exiting with its verdict.

    session = Session("JOB_RESULT", max_ticks=3000, fields=lambda: dict(checks=checks))
    session.start(step)          # step() every 0.05 s, the first after 0.5 s
    ... session.finish(ok, **more_fields)

Exit status: 0 when ok, 1 when not or when step() raised (its traceback is printed first), 3
when step() ran max_ticks times without finishing (a timeout)."""

import json
import os
import sys
import traceback

import bpy


class Session:
    def __init__(self, tag, max_ticks, fields=dict):
        self.tag = tag
        self.max_ticks = max_ticks
        self.fields = fields
        self.ticks = 0

    def finish(self, ok, status=None, **extra):
        print(self.tag + " " + json.dumps(dict(ok=ok, **self.fields(), **extra)))
        sys.stdout.flush()
        os._exit((0 if ok else 1) if status is None else status)

    def start(self, step):
        def tick():
            self.ticks += 1
            if self.ticks > self.max_ticks:
                self.finish(False, status=3, timeout=True)
            try:
                step()
            except Exception:
                traceback.print_exc()
                self.finish(False, exception=True)
            return 0.05

        bpy.app.timers.register(tick, first_interval=0.5)
