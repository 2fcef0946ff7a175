# The communication doors' settings (docs/comm.md): S7 PUT/GET and OPC UA, as an S7-1200 offers them.
#   camdrum run --s7 1102 --opcua 4840 --comm-config examples/comm.yaml
#   camdrum hmi --s7 --opcua --comm-config examples/comm.yaml
# Every field has a safe default (PUT/GET off, no unsecured OPC UA, nobody's certificate trusted); this file
# turns on what a lab bench usually wants: PUT/GET for a SCADA reading the tags, and anonymous observers.
s7:
  put_get: true            # TIA Portal: "Permit access with PUT/GET communication" (default false)
  read_only: false         # true: S7 serves reads and refuses every write
data_blocks:
  2: {name: Steps, optimised: false}   # the step table, visible to S7 ("optimized block access" off)
opcua:
  security: [Basic256Sha256_SignAndEncrypt, Basic256Sha256_Sign]   # add None to allow no security
  certificate: null        # server certificate and private key (PEM or DER); made on first start if null
  private_key: null
  trusted: []              # more folders of trusted client certificates (besides <state>/pki/trusted)
  revoked: []              # folders of certificate revocation lists
  users_file: null         # the HMI's users file (hmi_users.yaml) to let its operators write; null: nobody
  anonymous: true          # sessions without a user name, as observers
  plc_name: PLC_1
