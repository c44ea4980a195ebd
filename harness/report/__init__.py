"""Output for people and machines: terminal text, HTML reports and the class index, JUnit XML, Gradescope JSON. Knows no GL."""
