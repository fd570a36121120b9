# Defaults of the bag_player node (mm_bag.params.BagPlayerParams; docs/mm_bag.md).
# topics (default: empty, every topic) and reply_after_topics (empty) are not listed: a parameter
# file cannot give an empty list a type. source is required: a scenario sets it ("${source}").
bag_player:
  ros__parameters:
    source: ''
    exclude_regex: ''
    clock_rate_hz: 100.0
    start_paused: true
    rate: 1.0
    reply_topic: ''
    reply_timeout_s: 0.5
    reply_period_s: 0.0
    follow_clock: false
    follow_clock_lead_s: 0.0
