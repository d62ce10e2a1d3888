# A header line of 1,000,001 distinct names (c0,c1,...), then one row.
/usr/bin/python3 -c "
import sys
sys.stdout.write(','.join('c%d' % i for i in range(1000001)) + '\n0\n')" > "$1/poses.csv"
