truncate -s 600M "$1/poses.csv"
