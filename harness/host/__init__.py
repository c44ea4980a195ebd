"""The host stage: the student's C++ program built over the course framework, run headless and
recorded (issue 23). Only the recording's Python API is here in this worktree."""
