#!/usr/bin/env bash
# The layering check catches what it is for: a back edge added to a scratch copy of the tree,
# one per rule, each must make tests/cli/layering.sh fail (layering.sh --self-test).
exec bash "$(dirname "$0")/layering.sh" --self-test
