"""Run time of the same test files in two checkouts: the issue-7 "no slower" figure.

Usage: python bench/like_for_like_run.py CLONE FILE_LIST
  CLONE: a fresh clone (beside ../shared so the data is found) checked out at the commit to
  measure; FILE_LIST: the test files, one per line (git ls-tree -r --name-only 387e351 tests).
It installs the clone's venv, runs pytest -n 2 on those files and prints the pytest line, the
wall time and the CPU time (user + sys of pytest and every process it waited for) of the run.
CPU time is the figure: wall time on a shared machine counts the other jobs.
"""
import subprocess, sys, time, resource, os
repo, files = sys.argv[1], sys.argv[2]
os.chdir(repo)
t0 = time.time()
subprocess.run("python3 -m venv .venv && .venv/bin/pip install -q -e '.[test]'", shell=True, check=True)
t1 = time.time(); r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
tests = open(files).read().split()
tests = [t for t in tests if t.split('/')[-1].startswith('test_')]
p = subprocess.run([".venv/bin/python", "-m", "pytest", "-n", "2", "-q", "-p", "no:cacheprovider", *tests], capture_output=True, text=True)
t2 = time.time(); r2 = resource.getrusage(resource.RUSAGE_CHILDREN)
cpu = (r2.ru_utime - r1.ru_utime) + (r2.ru_stime - r1.ru_stime)
print(p.stdout.strip().splitlines()[-1])
print(f"install {t1-t0:.0f}s  pytest wall {t2-t1:.0f}s  pytest cpu {cpu:.0f}s  load {os.getloadavg()}")
