"""MuJoCo physics: the plant (``mujoco_plant``), the car settled on its tyres at its start
(``settle``), the off-screen OpenGL backend (``gl``) and the run's video (``video``)."""
