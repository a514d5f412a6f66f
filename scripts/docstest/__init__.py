"""The docs test's parts (scripts/docs_test.py runs them): fences, the
server, one runner per language, and the output comparison."""
