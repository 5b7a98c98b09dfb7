"""``parksuite validate``: the stage registry (:mod:`.registry`), what a stage is handed
(:mod:`.context`), the stages by group (``stages_*``), the work they spread over the cores
(:mod:`.jobs`) and the run that schedules them and writes the results and reports (:mod:`.run`).
"""
