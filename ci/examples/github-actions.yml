# GitHub Actions: copy to .github/workflows/recoil-report.yml in the repository that holds the
# pistol configurations (reports/*.toml). It builds recoil, writes every report, publishes
# reports/out/ as an artifact and shows the design limits as test results.
name: recoil design report
on: [push, pull_request]

jobs:
  report:
    runs-on: ubuntu-latest
    container: debian:12        # the Debian 12 packages the Makefile installs
    steps:
      - name: Tools the checkout needs
        run: apt-get update -qq && apt-get install -y -qq --no-install-recommends git make ca-certificates
      - uses: actions/checkout@v4
      # Installs the missing Debian packages, builds and writes reports/out/<name>/,
      # reports/out/index.html and reports/out/junit.xml. With --fail-on-limit the step fails
      # (exit 5) when a design limit fails, and a design whose run fails exits 3; both only
      # after every report is written. Without REPORT_FLAGS a failed limit exits 0.
      - name: Reports
        run: make report REPORT_FLAGS=--fail-on-limit
      - name: Publish the reports
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: recoil-reports
          path: reports/out/
      - name: Limits as test results
        if: always()
        uses: mikepenz/action-junit-report@v4
        with:
          report_paths: reports/out/junit.xml
