"""``ros2 run omnibase_bag repair BAG [-o OUTPUT]``: a finished bag from an unfinished recording.

A recorder killed without warning (SIGKILL, power loss) or stopped by a full disk leaves an MCAP
file without summary; every message up to its last complete chunk is still there.  This command
copies those messages, with their schemas, channels, times and the recorder's metadata records
(the platform), into a new finished bag (default
``<BAG>_repaired``) that ``ros2 bag info``, ``ros2 bag play``, replay and analyze accept.
"""
from __future__ import annotations

import argparse
import itertools
import sys
from pathlib import Path

from .definitions import MessageDefinition
from .errors import BagError
from .offered_qos import parse_profiles
from .reader import find_mcap_file, salvage
from .writer import BagWriter

__all__ = ['main', 'repair']


def repair(source: str | Path, output: str | Path) -> int:
    """Write the salvageable messages of ``source`` into the bag ``output``; return their count."""
    path = find_mcap_file(source)
    metadata: dict[str, dict[str, str]] = {}
    records = salvage(path, metadata)
    first = next(records, None)  # the source is checked before the output is created
    if first is None:
        raise BagError(f'{path}: no readable message')
    channels: dict[int, int] = {}
    with BagWriter(output, metadata=metadata) as bag:  # the platform record, read before the first message
        for schema, channel, message in itertools.chain([first], records):
            if channel.id not in channels:
                definition = (MessageDefinition(schema.encoding, schema.data.decode(errors='replace'))
                              if schema else MessageDefinition('', ''))
                try:
                    offers = parse_profiles(channel.metadata.get('offered_qos_profiles', ''))
                except ValueError:
                    offers = []
                channels[channel.id] = bag.add_topic(channel.topic, schema.name if schema else '', definition,
                                                     offers, channel.metadata.get('topic_type_hash', ''))
            bag.write(channels[channel.id], message.log_time, message.data, message.publish_time)
    return bag.message_count


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``ros2 run omnibase_bag repair``."""
    parser = argparse.ArgumentParser(prog='repair', description=__doc__.splitlines()[0])
    parser.add_argument('bag', help='bag directory or .mcap file of the unfinished recording')
    parser.add_argument('-o', '--output', help='bag directory to create (default: <bag>_repaired)')
    args = parser.parse_args(argv)
    output = args.output or str(args.bag).rstrip('/').removesuffix('.mcap') + '_repaired'
    try:
        count = repair(args.bag, output)
    except BagError as error:
        print(f'repair: {error}', file=sys.stderr)
        return 1
    print(f'repair: {count} messages written to {output}')
    return 0
