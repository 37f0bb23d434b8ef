def write(folder):
    raise SystemExit("report: not yet")
