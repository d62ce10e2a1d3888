#!/bin/sh
# What an interrupted run of another campaign left beside the report.
mkdir -p "$1/.report.partial/.resume"
echo '{"config": "another campaign"}' > "$1/.report.partial/.resume/campaign.json"
