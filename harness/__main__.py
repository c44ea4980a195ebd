try:
    from harness.cli import entry
except KeyboardInterrupt:  # Ctrl-C while the package itself imports: one line, exit 130 (harness.cli.main)
    import sys

    print("harness: interrupted (Ctrl-C) before it began; nothing was done", file=sys.stderr)
    raise SystemExit(130) from None

entry()
