"""The MJCF models (Menagerie style) built from a scenario: the car (``car``: bodies, Ackermann
steering, tyres, actuators and meshes), the scene around it (``scene``: ground, slot lines,
kerb, parked cars, lights, cameras, keyframes; ``obstacles``: polygon obstacles extruded),
their text (``text``), and the committed built-in models regenerated (``generate``)."""
