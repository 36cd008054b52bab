"""Campaigns of the formation study on a Dask cluster: `python -m formation_campaign
CAMPAIGN.toml [--scheduler tcp://HOST:8786] [--out DIR] [--resume] [--orchestrator PATH]`.

The orchestrator expands the campaign (`--list --json`), runs the cases (`--serve`, one
long-lived process per worker thread) and writes campaign.csv and the summary (`--collect`);
this package only distributes the cases. See docs/campaigns.md.
"""
