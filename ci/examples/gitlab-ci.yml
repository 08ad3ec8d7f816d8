# GitLab CI: copy to .gitlab-ci.yml in the repository that holds the pistol configurations
# (reports/*.toml). It builds recoil, writes every report, keeps reports/out/ as an artifact
# and reads the JUnit file, so each design limit shows up as a test in the merge request.
recoil-report:
  image: debian:12              # the Debian 12 packages the Makefile installs
  before_script:
    - apt-get update -qq && apt-get install -y -qq --no-install-recommends make
  script:
    # Installs the missing Debian packages, builds and writes reports/out/<name>/,
    # reports/out/index.html and reports/out/junit.xml. With --fail-on-limit the job fails
    # (exit 5) when a design limit fails, and a design whose run fails exits 3; both only after
    # every report is written. Without REPORT_FLAGS a failed limit exits 0.
    - make report REPORT_FLAGS=--fail-on-limit
  artifacts:
    when: always
    expose_as: recoil reports
    paths:
      - reports/out/
    reports:
      junit: reports/out/junit.xml
