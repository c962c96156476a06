"""pyarrow reads a data set built by `armo dataset build` (run by tests/run): every shard opens,
its rows are the ones index.csv lists for that shard (same ids, categories and split), and every
model is in model space (coordinates within [-1, 1]).

    python tests/python/read_dataset.py DATA     # with a Python that has pyarrow
"""
import csv
import glob
import os
import sys

import pyarrow.parquet as pq

folder = sys.argv[1]
index = list(csv.DictReader(open(os.path.join(folder, "index.csv"))))
expected = {(r["shard"], r["id"]): r for r in index}
shards = sorted(glob.glob(os.path.join(folder, "*-*.parquet")))
assert shards, f"{folder}: no shards"
seen = set()
for shard in shards:
    name = os.path.basename(shard)
    table = pq.read_table(shard)
    for id_, category, vertices in zip(
        table.column("id").to_pylist(), table.column("category").to_pylist(), table.column("vertices").to_pylist()
    ):
        row = expected.get((name, id_))
        assert row is not None, f"{name}: {id_} is not in index.csv for this shard"
        assert row["category"] == category, (name, id_, category)
        assert name.startswith(row["split"] + "-"), (name, row["split"])
        assert vertices and all(-1.0001 <= v <= 1.0001 for v in vertices), (name, id_)
        seen.add((name, id_))
missing = set(expected) - seen
assert not missing, f"index.csv lists rows no shard has: {sorted(missing)[:5]}"
print(f"pyarrow: {len(shards)} shards, {len(seen)} rows, as index.csv lists")
