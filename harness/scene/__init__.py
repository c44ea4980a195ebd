"""Scenes: the camera and model transforms of eqs. 3-6, the platonic solids and the suite's cases.
Pure data and mathematics: nothing here knows GL."""
