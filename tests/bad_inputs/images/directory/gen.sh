# a folder given as an image
c="$(dirname "$0")/../../common"
mkdir "$1/folder.png"
