"""Documented check (not run by tests/run: pyarrow is not on the test machine): every shard of a data set
built by `armo dataset build` reads in pyarrow, with as many rows as index.csv lists, and its models are in
model space (coordinates within [-1, 1]).

    python3 -m venv /tmp/pa && /tmp/pa/bin/pip install pyarrow
    /tmp/pa/bin/python tests/python/read_dataset.py DATA
"""
import csv
import glob
import sys

import pyarrow.parquet as pq

folder = sys.argv[1]
shards = sorted(glob.glob(f"{folder}/*-*.parquet"))
rows = 0
for shard in shards:
    table = pq.read_table(shard)
    rows += table.num_rows
    for vertices in table.column("vertices").to_pylist():
        assert all(-1.0001 <= v <= 1.0001 for v in vertices), shard
listed = sum(1 for _ in csv.DictReader(open(f"{folder}/index.csv")))
print(f"{len(shards)} shards, {rows} rows, index.csv lists {listed}")
sys.exit(0 if rows == listed else 1)
