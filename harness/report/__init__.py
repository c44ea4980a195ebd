"""Output for people and machines: terminal text, HTML reports and the class index, JUnit XML,
Gradescope JSON. Knows no GL.

verdict        what a status means to a reader, from harness.status's policy (every output)
sanitize       student text made printable; format: numbers, points, durations
text           the terminal;  junit, gradescope: CI and the autograder
html           the submission report (submission_view, excerpt: its content; images: pictures)
class_index    the class index (charts: its pictures)
templating     Jinja2 with autoescape; templates/: the pages' markup, CSS and the sort script
"""
