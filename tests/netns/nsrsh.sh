#!/bin/sh
# A remote shell with ssh's calling convention whose hosts are network
# namespaces: `nsrsh.sh NS COMMAND...` joins COMMAND's words and runs them with
# sh inside namespace NS, as `ssh HOST COMMAND...` runs them on HOST. For
# deploy/launch.sh: LAW_RSH=tests/netns/nsrsh.sh. Needs root.
ns="$1"
shift
exec ip netns exec "$ns" sh -c "$*"
