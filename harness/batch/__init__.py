"""A whole class: find submissions, grade each in an isolated worker process with limits, keep results in a store."""
