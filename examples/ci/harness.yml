# GitHub Actions: test the harness, then grade the submissions folder and publish the reports.
# Copy to .github/workflows/harness.yml. Jobs run in a Debian container on ubuntu-latest: Mesa
# llvmpipe (software OpenGL through EGL) renders, so no GPU is needed. Grading runs when started
# by hand (Actions > shader-harness > Run workflow) on a folder of submissions in the repository.
name: shader-harness

on:
  push:
  pull_request:
  workflow_dispatch:
    inputs:
      submissions:
        description: "folder of submissions to grade (one subfolder per student)"
        default: submissions
        required: true
      framework:
        description: "the course framework's folder in the repository (empty: grade the shaders only)"
        default: ""
        required: false

permissions:
  contents: read

jobs:
  test:
    # The same clean Debian as .ci/run expects: root, nothing preinstalled. (On a stock
    # ubuntu-latest runner `apt-get install chromium` is a snap stub; Debian's is real.)
    runs-on: ubuntu-latest
    container: debian:bookworm
    timeout-minutes: 30
    steps:
      - name: Base tools
        run: |
          apt-get update -q
          DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
            ca-certificates git make python3 python3-venv python3-pip
      - uses: actions/checkout@v4
      # .ci/run installs Mesa (EGL + llvmpipe) and Chromium (report browser tests) when
      # missing, then runs `make test`.
      - name: Test
        run: bash .ci/run

  grade:
    needs: test
    runs-on: ubuntu-latest
    container: debian:bookworm
    timeout-minutes: 60
    if: github.event_name == 'workflow_dispatch'
    env:
      PYOPENGL_PLATFORM: egl
      SUBMISSIONS: ${{ inputs.submissions }}
      HARNESS_FRAMEWORK: ${{ inputs.framework }}
    steps:
      - name: System libraries (Python; Mesa llvmpipe through EGL)
        run: |
          apt-get update -q
          DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
            ca-certificates git python3 python3-venv python3-pip \
            libegl1 libgl1 libgl1-mesa-dri libegl-mesa0 \
            g++ libegl-dev libopengl-dev x11proto-dev binutils bubblewrap
      - uses: actions/checkout@v4
      - name: Install the harness
        run: |
          python3 -m venv /opt/harness
          /opt/harness/bin/pip install -q .
          echo /opt/harness/bin >> "$GITHUB_PATH"
      - name: Grade
        # Exit status 1 (some submission fails) is a normal outcome of grading; only a usage
        # problem (2) or a harness bug (3) fails this step. The JUnit file marks harness
        # problems as <error>, wrong results as <failure>.
        run: |
          set +e
          harness grade "$SUBMISSIONS" --out reports --jobs 2   # writes reports/junit.xml too
          rc=$?
          echo "harness grade exited with $rc"
          if [ "$rc" -ge 2 ]; then exit "$rc"; fi
      - name: Upload the reports (open reports/index.html)
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: shader-reports
          path: reports/
          if-no-files-found: warn
          retention-days: 30
      - name: Summary
        if: always()
        run: |
          python3 - <<'PY' >> "$GITHUB_STEP_SUMMARY"
          import xml.etree.ElementTree as ET, os
          p = "reports/junit.xml"
          if not os.path.exists(p):
              print("No JUnit file was written: see the Grade step's log."); raise SystemExit
          r = ET.parse(p).getroot()
          print(f"**{len(r)} submissions**: {r.get('tests')} checks, {r.get('failures')} failing, "
                f"{r.get('errors')} harness errors, {r.get('skipped')} graded by hand. "
                "Download the `shader-reports` artifact and open `index.html`.")
          PY
